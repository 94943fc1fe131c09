// Camera calibration from ChArUco board images (OpenCV's aruco module): each image's
// markers identify the board's chessboard corners, refined to sub-pixel accuracy, and
// calibrateCameraCharuco fits pinhole intrinsics and Brown-Conrady distortion (k1, p1, p2;
// k2 and k3 held at 0: through a rig's long lens the field is too narrow to tell them apart
// from k1, and left free they run off to meaningless values). The simulator renders such images
// (calibration_views), so tests know the true parameters.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/image.h"
#include "simulator/camera_model.h"
#include "simulator/perspective_camera.h"
#include "simulator/sample_plate.h"

namespace btf {

/// The calibration board `btf calibrate` prints and renders by default, and the simulated
/// pipeline uses: 7 × 5 squares of 20 mm, 14 mm markers.
inline constexpr CharucoSpec kCalibrationBoard{7, 5, 20, 14};

struct CalibrationResult {
    Intrinsics intrinsics;
    double rms_px = 0;
    std::vector<double> per_view_rms_px;
    std::vector<std::string> used, skipped;  ///< image names; skipped with the reason
};

/// `base` with the calibrated intrinsics and the calibration's figures (RMS, views used).
CameraModel with_calibration(CameraModel base, const CalibrationResult& calibration);

/// Calibrates from images of `board` (names label them in messages). Needs at least
/// `min_views` images with at least 8 corners each; throws InputError listing what was
/// found otherwise. All images must share one size.
CalibrationResult calibrate_charuco(const std::vector<Image>& images,
                                    const std::vector<std::string>& names, const CharucoSpec& board,
                                    int min_views = 5);

/// Reads the images and calibrates (InputError naming a file that cannot be read).
CalibrationResult calibrate_charuco_files(const std::vector<std::filesystem::path>& files,
                                          const CharucoSpec& board, int min_views = 5);

/// `count` simulated linear raw frames of the board in front of `camera`, at about the rig's
/// distance and turned all round: every fourth nearly square-on (it fixes the aspect ratio),
/// the others tilted 30-55 degrees (they fix the focal length). Deterministic in `seed`.
std::vector<Image> calibration_views(const CameraModel& camera, const CharucoSpec& board, int count,
                                     uint64_t seed);

/// The simulated rig's calibration: `count` calibration_views of kCalibrationBoard in front
/// of `camera` (named "board 0", "board 1", ... in messages), calibrated.
CalibrationResult calibrate_simulated(const CameraModel& camera, int count, uint64_t seed);

}  // namespace btf
