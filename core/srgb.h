// The sRGB transfer curve, both ways: encoding linear values for 8-bit previews and contact
// sheets, decoding display-encoded camera files and imported images (8-bit JPEG, PNG) to the
// linear values datasets hold.
#pragma once

#include <cstdint>
#include <vector>

#include "core/image.h"

namespace btf {

/// The sRGB encoding of one linear value in [0, 1].
float linear_to_srgb(float linear);

/// The sRGB transfer function's inverse for one encoded value in [0, 1].
float srgb_to_linear(float encoded);

/// Linear values times `exposure`, clamped to [0, 1], as 8-bit sRGB (3 channels out of an
/// image with at least 3, else 1); non-finite values become 0.
std::vector<uint8_t> to_srgb8(const Image& image, float exposure = 1.0f);

/// Decodes all colour channels (the first three) of an image in place; alpha stays.
void srgb_decode(Image& image);

}  // namespace btf
