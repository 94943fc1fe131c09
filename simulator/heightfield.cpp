#include "simulator/heightfield.h"

#include <algorithm>

#include "core/error.h"

namespace btf {

Heightfield::Heightfield(int width, int height, float albedo)
    : width_(width),
      height_(height),
      heights_(size_t(width) * size_t(height), 0.0f),
      albedo_(size_t(width) * size_t(height), Rgb{albedo, albedo, albedo}),
      lobe_(size_t(width) * size_t(height), 0) {
    if (width < 1 || height < 1) throw Error("heightfield: size must be at least 1 x 1 texels");
}

uint8_t Heightfield::add_lobe(const GlossyLobe& lobe) {
    if (lobes_.size() >= 255) throw Error("heightfield: more than 255 glossy lobes");
    lobes_.push_back(lobe);
    return uint8_t(lobes_.size());
}

float Heightfield::min_height() const {
    return *std::min_element(heights_.begin(), heights_.end());
}
float Heightfield::max_height() const {
    return *std::max_element(heights_.begin(), heights_.end());
}

}  // namespace btf
