#include "acquisition/srgb.h"

#include <algorithm>
#include <cmath>

namespace btf {

float srgb_to_linear(float s) {
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

void srgb_decode(Image& image) {
    int colour = std::min(image.channels(), 3);
    for (size_t p = 0; p < image.pixel_count(); ++p)
        for (int c = 0; c < colour; ++c) {
            float& v = image.data()[p * size_t(image.channels()) + size_t(c)];
            v = srgb_to_linear(v);
        }
}

}  // namespace btf
