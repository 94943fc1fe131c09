// HDR merge: an exposure series of one view turned into linear radiance. Each frame has its
// dark frame subtracted; a pixel counts from every frame where it is neither clipped (at full
// well) nor lost in the noise floor, weighted by exposure (for shot-noise-limited pixels the
// maximum-likelihood estimate is the sum of signals over the sum of exposures); 8-bit sRGB
// frames are first linearised with the camera's response (camera_response.h). Automatic
// bracketing picks the series from the clipped fraction.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "acquisition/camera_response.h"
#include "core/image.h"

namespace btf {

/// One raw frame (values in [0, 1] of full scale) and its relative exposure, with the dark
/// frame taken at the same exposure with the lamp off.
struct ExposureFrame {
    Image frame;
    Image dark;
    double exposure = 1;
};

struct HdrMergeOptions {
    double clip_level = 0.98;   ///< raw values at or above this are clipped
    double noise_floor = 0.01;  ///< dark-subtracted values below this carry no signal
    /// For cameras storing tone-mapped 8-bit codes: their inverse response, applied to frame
    /// and dark frame before the subtraction (the clip level applies to the stored value).
    /// Null: the frames are linear.
    const CameraResponse* response = nullptr;
};

struct HdrResult {
    Image radiance;  ///< dark-subtracted signal per unit exposure
    /// Fraction of pixels clipped in every frame (no valid sample; the shortest exposure's
    /// value is kept), and the same for pixels under the noise floor in every frame.
    double clipped_fraction = 0, dark_fraction = 0;
};

/// Throws InputError for an empty series, mismatched sizes or a non-positive exposure.
HdrResult merge_exposures(const std::vector<ExposureFrame>& series,
                          const HdrMergeOptions& options = {});

/// Fraction of values at or above the clip level.
double clipped_fraction(const Image& frame, double clip_level = 0.98);

struct BracketOptions {
    double start_exposure = 2.0;
    double step = 4.0;           ///< ratio between exposures
    double max_clipped = 0.002;  ///< shorten until at most this fraction clips
    int max_frames = 5;
    double min_exposure = 1e-3;
};

/// Automatic bracketing: takes frames (through `take`, which returns a raw frame for an
/// exposure) from the start exposure down by `step` until the clipped fraction is small,
/// then one longer exposure for the shadows. Returns the exposures taken, in order.
std::vector<double> bracket_exposures(const std::function<double(double)>& clipped_at,
                                      const BracketOptions& options = {});

}  // namespace btf
