// SamplePlate: what the camera of a real rig looks at. The heightfield sample sits in a
// square window of a flat frame printed as a ChArUco board (chessboard squares with ArUco
// markers from OpenCV's DICT_4X4_50 in the white ones: the markers identify, the chessboard
// corners locate to a small fraction of a pixel), with a white reference patch of known
// albedo; the same flat-plate type with no window is a ChArUco calibration board. Plate frame = the
// sample frame (x right, y up, z the normal), in millimetres, origin at the centre of the window.
#pragma once

#include <array>
#include <optional>
#include <vector>

#include "core/image.h"

namespace btf {

/// An axis-aligned rectangle on the plate, millimetres.
struct PlateRect {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool contains(double x, double y) const { return x >= x0 && x < x1 && y >= y0 && y < y1; }
};

/// A ChArUco board: squares_x x squares_y squares, markers in the white ones.
struct CharucoSpec {
    int squares_x = 9, squares_y = 7;
    double square_mm = 24, marker_mm = 17;
};

/// A chessboard corner of the printed board (its ChArUco id) where it lies on the plate.
struct PlateCorner {
    int id = 0;
    double x = 0, y = 0;
};

/// An ArUco marker of the printed board where it lies on the plate (its outline's bounds).
struct PlateMarker {
    int id = 0;
    PlateRect bounds;
};

struct SamplePlate {
    /// The plate's printed albedo (1 channel), covering `extent`; row 0 at the top (+y).
    Image albedo;
    PlateRect extent;
    /// The window showing the heightfield (the sample region, square), if any.
    std::optional<PlateRect> window;
    /// The board printed on the plate, and the corners usable for the pose (those the window
    /// or the white patch do not touch).
    CharucoSpec board;
    std::vector<PlateCorner> corners;
    /// Every marker printed (the window may hide some).
    std::vector<PlateMarker> markers;
    /// The white reference patch and its albedo.
    std::optional<PlateRect> white_patch;
    double white_albedo = 0;

    /// Printed albedo at a plate point (0 outside the plate: the rig's black surround).
    float albedo_at(double x, double y) const;
};

/// The default sample plate: an 8 x 8 board of 10 mm squares whose central 4 x 4 are the
/// window for the sample, the white patch (albedo 0.9) on a square of the bottom border.
struct SamplePlateOptions {
    int squares = 8, window_squares = 4;
    double square_mm = 10, marker_mm = 7;
    double frame_albedo = 0.8, ink_albedo = 0.04, white_albedo = 0.9;
    double texel_mm = 0.1;  ///< resolution of the printed albedo
};
SamplePlate make_sample_plate(const SamplePlateOptions& options = {});

/// A plate worn in use, for tests of what the acquisition makes of it: the `missing` markers
/// painted over in the paper's albedo (gone), the `scratched` ones crossed by an ink stroke
/// through their middle (a third of their height: the code no longer reads). Ids the plate
/// does not print are ignored.
struct PlateDamage {
    std::vector<int> missing, scratched;
    bool empty() const { return missing.empty() && scratched.empty(); }
};
SamplePlate damage_plate(SamplePlate plate, const PlateDamage& damage, double paper_albedo = 0.8,
                         double ink_albedo = 0.04);

/// A flat ChArUco board (no window), centred on the origin, for calibration images.
SamplePlate make_charuco_plate(const CharucoSpec& spec, double texel_mm = 0.1);

}  // namespace btf
