// Camera response: for cameras whose firmware stores 8-bit tone-mapped codes (sRGB JPEG/PNG),
// the inverse response that turns a code back into linear signal, recovered from an exposure
// series of a static scene with OpenCV's Debevec-Malik calibration (cv::CalibrateDebevec),
// stored in camera.yaml (CameraModel::response) and applied by the HDR merge.
#pragma once

#include <array>
#include <vector>

#include "core/image.h"

namespace btf {

/// 256 linear values per code, one per channel (RGB): CameraModel::response's layout.
using CameraResponse = std::vector<std::array<float, 3>>;

/// The inverse response from frames (values = code / 255, 3 channels) of one static scene at
/// the given relative exposures, scaled so that code 128 maps to its sRGB value. Throws InputError
/// for fewer than 3 frames, mismatched sizes, or non-positive exposures.
CameraResponse recover_camera_response(const std::vector<Image>& frames,
                                       const std::vector<double>& exposures);

/// The nominal sRGB decoding as a response table (for an sRGB camera not calibrated yet).
CameraResponse srgb_response();

/// The linear value of a stored value (code / 255) in channel c.
inline float linearise(const CameraResponse& r, float stored, int c) {
    int code = int(stored * 255.0f + 0.5f);
    code = code < 0 ? 0 : code > 255 ? 255 : code;
    return r[size_t(code)][size_t(c < 3 ? c : 2)];
}

}  // namespace btf
