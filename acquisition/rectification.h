// Rectification of a perspective capture: find the sample plate's ChArUco markers and
// chessboard corners, estimate the plate's pose with the camera's intrinsics (solvePnP over
// the corners, refined by aligning the whole print: plate_alignment.h), and
// resample the sample window onto the texture plane at the dataset's size with an area
// filter (each texel averages a grid of bicubic lookups through the lens, dense enough for
// its footprint, so a plate seen small at grazing angles does not alias; OpenCV's remap and
// area resize), plus a validity mask
// where the warp has no data. The measured view direction is the camera centre as the pose
// places it.
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "core/image.h"
#include "simulator/camera_model.h"
#include "simulator/sample_plate.h"
#include "simulator/sensor_rays.h"

namespace btf {

/// The plate's pose as measured: x_camera = rotation * x_plate + translation (mm).
struct PlatePose {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    double reprojection_rms_px = 0;  ///< of the chessboard corners, at the corners' pose
    /// Too few chessboard corners were found: the pose started from the markers' corners
    /// (and `reprojection_rms_px` is theirs); only an aligned pose of this kind is kept.
    bool from_marker_corners = false;
    /// The alignment of the whole print that refined the corners' pose (plate_alignment.h):
    /// edge pixels fitted (0: not refined), its residual and the view's 1-sigma uncertainty.
    int aligned_pixels = 0, alignment_iterations = 0;
    double alignment_residual = 0, view_sigma_deg = 0;
    std::vector<int> marker_ids;  ///< the markers detected
    /// Their outlines (4 corners per id, OpenCV order) and the chessboard corners the pose
    /// rests on, in image pixels, for drawings.
    std::vector<std::array<double, 2>> marker_corners_px, corners_px;

    Eigen::Vector3d camera_centre() const { return -rotation.transpose() * translation; }
    /// Direction from the plate origin to the camera centre (the measured view).
    Direction view() const;
    /// The turntable angle this pose implies for a camera at world azimuth `camera_azimuth_deg`.
    double turntable_deg(double camera_azimuth_deg) const;
};

/// A pose, or why there is none ("3 of 7 markers found (need 4)").
struct PoseResult {
    std::optional<PlatePose> pose;
    std::string problem;
};

/// What a usable pose needs.
struct PoseOptions {
    int min_markers = 3, min_corners = 8;
    /// Largest reprojection RMS of the corners (a blurred or damaged plate shows there).
    double max_rms_px = 1.0;
    /// Refine the corners' pose by aligning the whole print (plate_alignment.h); then the
    /// view's 1-sigma uncertainty must stay under `max_view_sigma_deg`, the aligned pose
    /// near the corners' (within `max_alignment_shift_deg` of view) and the print's residual
    /// under `max_alignment_residual` (in albedo; a sharp, intact plate fits to about 0.02).
    bool align = true;
    double max_view_sigma_deg = 0.05, max_alignment_shift_deg = 2.0;
    double max_alignment_residual = 0.06;
};

/// Detects the plate's markers and corners in a linear frame (any scale: it is normalised to
/// its bright end for detection) and estimates the pose: the ChArUco corners' (solvePnP),
/// refined by aligning the print. Markers are decoded with OpenCV's default error correction
/// and with the dictionary's full capacity (grazing views); the pose on more corners is kept.
/// The alignment fits along `lens`, the calibrated camera's rays: build it once for the
/// frames of a capture.
PoseResult estimate_plate_pose(const Image& frame, const SamplePlate& plate, const SensorRays& lens,
                               const PoseOptions& options = {});

/// Projects a plate point (mm, z = 0 unless given) to distorted pixel coordinates.
Eigen::Vector2d project(const Intrinsics& k, const PlatePose& pose, const Eigen::Vector3d& p);

struct Rectified {
    Image image;  ///< the frame's channels on the texture grid (row 0 at +y)
    Image mask;   ///< 1 channel: 1 where every sample's interpolation lay inside the frame
    std::array<int, 2> samples{1, 1};  ///< the area filter's grid per texel (along x, y)
};

/// Resamples `region` of the plate (the window, or any rectangle) to width x height texels.
Rectified rectify(const Image& frame, const Intrinsics& k, const PlatePose& pose,
                  const PlateRect& region, int width, int height);

/// The frame with the detected marker outlines and ids drawn (8-bit sRGB preview pixels,
/// 3 channels), for the report.
std::vector<uint8_t> draw_detection(const Image& frame, const PlatePose* pose, float exposure);

}  // namespace btf
