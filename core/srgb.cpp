// The sRGB transfer curve (IEC 61966-2-1).
#include "core/srgb.h"

#include <algorithm>
#include <cmath>

namespace btf {

float linear_to_srgb(float v) {
    return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

float srgb_to_linear(float s) {
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
}

std::vector<uint8_t> to_srgb8(const Image& image, float exposure) {
    const int out_c = image.channels() >= 3 ? 3 : 1;
    std::vector<uint8_t> out(image.pixel_count() * size_t(out_c));
    for (size_t i = 0; i < image.pixel_count(); ++i) {
        for (int c = 0; c < out_c; ++c) {
            float v = image.data()[i * size_t(image.channels()) + size_t(c)] * exposure;
            if (!std::isfinite(v)) v = 0;
            v = std::clamp(v, 0.0f, 1.0f);
            out[i * size_t(out_c) + size_t(c)] = uint8_t(std::lround(linear_to_srgb(v) * 255.0f));
        }
    }
    return out;
}

void srgb_decode(Image& image) {
    const int colour = std::min(image.channels(), 3);
    for (size_t p = 0; p < image.pixel_count(); ++p)
        for (int c = 0; c < colour; ++c) {
            float& v = image.data()[p * size_t(image.channels()) + size_t(c)];
            v = srgb_to_linear(v);
        }
}

}  // namespace btf
