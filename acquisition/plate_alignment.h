// Plate alignment: refines a plate pose (from the ChArUco corners) by aligning the whole
// printed frame to the captured one. Every pixel near an edge of the print (the chessboard,
// every marker's cells, the white patch, the plate's outline) is predicted as the print's
// albedo integrated over the pixel's footprint on the plate at the pose, times a smooth
// illumination (the lamp's falloff across the plate, linear in x and y), and Gauss-Newton
// moves the pose and the illumination to fit the frame (then once more without the pixels
// it leaves far off, so a damaged marker does not pull). Thousands of edge pixels instead of
// a few dozen corners: square on,
// a planar target shows its tilt only through perspective (hundredths of a pixel per tenth
// of a degree at the plate's edge), which the corners alone measure to a few tenths of a
// degree. The pose's covariance from the fit's Jacobian gives the view direction's
// uncertainty.
#pragma once

#include <optional>

#include "acquisition/rectification.h"
#include "core/image.h"
#include "simulator/camera_model.h"
#include "simulator/sample_plate.h"
#include "simulator/sensor_rays.h"

namespace btf {

struct PlateAlignment {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    int pixels = 0;             ///< the edge pixels fitted
    int iterations = 0;         ///< Gauss-Newton steps taken
    double residual_rms = 0;    ///< of the fit, in albedo (relative to the illumination)
    double view_sigma_deg = 0;  ///< 1-sigma uncertainty of the view direction (largest axis)
};

struct PlateAlignmentOptions {
    int max_iterations = 30;
    /// The window (the heightfield, whose look the print cannot predict) is left out with
    /// this margin (mm) around it.
    double window_margin_mm = 0.6;
    /// The work of a step: past this many print samples (edge pixels times each one's
    /// sub-samples over its footprint), a fixed pseudo-random 1 in k of the edge pixels is
    /// fitted.
    int max_samples = 100000;
};

/// Refines `start` (its rotation and translation) on a linear frame, along the rays of the
/// calibrated lens; nullopt when too few
/// edge pixels lie in view or the fit does not converge.
std::optional<PlateAlignment> align_plate(const Image& frame, const SamplePlate& plate,
                                          const SensorRays& lens, const PlatePose& start,
                                          const PlateAlignmentOptions& options = {});

}  // namespace btf
