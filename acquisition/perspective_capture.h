// One perspective capture, both halves: the simulated real camera taking an exposure series
// (and dark frames) of the sample plate at the rig's true pose, and the processing that turns
// any such series back into a rectified texture of reflectance-scaled radiance: HDR merge,
// vignetting correction, marker detection and plate pose, the measured view and light,
// white-reference normalisation and the warp to the texture plane.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/camera_placement.h"
#include "acquisition/hdr_merge.h"
#include "acquisition/rectification.h"
#include "simulator/perspective_camera.h"

namespace btf {

struct SeriesOptions {
    /// Relative exposures to take; empty: automatic bracketing.
    std::vector<double> exposures;
    BracketOptions bracket;
};

/// Renders the plate once at `placement` and exposes it as a series (each frame with its
/// own dark frame), deterministic in `seed`.
std::vector<ExposureFrame> take_series(const PerspectiveRenderer& renderer,
                                       const CameraModel& camera, const CameraPlacement& placement,
                                       const SeriesOptions& options, uint64_t seed);

/// A camera-response calibration series as the simulated rig takes it: the sample plate
/// (corn in its window) seen at 30 deg, one frame per relative exposure.
std::vector<Image> response_series(const CameraModel& camera, const std::vector<double>& exposures,
                                   uint64_t seed);

struct ProcessedCapture {
    Image texture;  ///< width x height texels of the window, radiance per unit irradiance
    Image mask;     ///< 1 where the warp had data
    std::optional<PlatePose> pose;
    Direction view, light;  ///< measured (pose) and kinematic light in the measured plate frame
    double lamp_irradiance = 0;
    HdrResult hdr;  ///< the merged frame (sensor space, vignetting corrected) and its stats
    std::array<int, 2> filter_samples{0, 0};  ///< the rectification's grid per texel (x, y)
    /// Empty when the capture is usable; else why the sample is missing.
    std::string problem;
};

/// Processes the series of one camera (its calibrated model), plate and rig into textures of
/// width x height texels: the lens' rays are computed once, for every series.
class CaptureProcessor {
  public:
    CaptureProcessor(CameraModel camera, SamplePlate plate, RigModel rig, int width, int height,
                     const HdrMergeOptions& merge = {});

    /// Needs the commanded light axes (and the rig's camera azimuth). Never throws for a bad
    /// capture: `problem` says what is wrong. Safe to call from several threads.
    ProcessedCapture process(const std::vector<ExposureFrame>& series,
                             const AxisPositions& commanded) const;

    const CameraModel& camera() const { return camera_; }

  private:
    CameraModel camera_;
    SamplePlate plate_;
    RigModel rig_;
    int width_, height_;
    HdrMergeOptions merge_;
    SensorRays lens_;
};

/// One series on its own (a CaptureProcessor made for it).
ProcessedCapture process_capture(const std::vector<ExposureFrame>& series,
                                 const CameraModel& camera, const SamplePlate& plate,
                                 const RigModel& rig, const AxisPositions& commanded, int width,
                                 int height, const HdrMergeOptions& merge = {});

}  // namespace btf
