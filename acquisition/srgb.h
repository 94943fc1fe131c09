// sRGB decoding for camera files and imported images that are display-encoded (8-bit JPEG,
// PNG): datasets hold linear values.
#pragma once

#include "core/image.h"

namespace btf {

/// The sRGB transfer function's inverse for one value in [0, 1].
float srgb_to_linear(float encoded);

/// Decodes all colour channels (the first three) of an image in place; alpha stays.
void srgb_decode(Image& image);

}  // namespace btf
