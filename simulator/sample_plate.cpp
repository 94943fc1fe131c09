#include "simulator/sample_plate.h"

#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace btf {

namespace {

/// A blank plate of the given half size filled with `albedo`.
SamplePlate blank(double half_w, double half_h, double texel_mm, double albedo) {
    SamplePlate p;
    p.extent = {-half_w, -half_h, half_w, half_h};
    p.albedo = Image(int(std::lround(2 * half_w / texel_mm)),
                     int(std::lround(2 * half_h / texel_mm)), 1, float(albedo));
    return p;
}

/// Pixel column/row of the plate albedo image at plate point (x, y).
std::array<int, 2> to_pixel(const SamplePlate& p, double x, double y) {
    double sx = p.albedo.width() / (p.extent.x1 - p.extent.x0);
    double sy = p.albedo.height() / (p.extent.y1 - p.extent.y0);
    return {int(std::lround((x - p.extent.x0) * sx)), int(std::lround((p.extent.y1 - y) * sy))};
}

/// Prints an 8-bit image (0 black .. 255 white) into the albedo with its top-left corner at
/// plate point (x0, y1).
void print(SamplePlate& p, const cv::Mat& img, double x0, double y1, double ink, double paper) {
    auto [c0, r0] = to_pixel(p, x0, y1);
    for (int r = 0; r < img.rows; ++r)
        for (int c = 0; c < img.cols; ++c) {
            int x = c0 + c, y = r0 + r;
            if (x < 0 || y < 0 || x >= p.albedo.width() || y >= p.albedo.height()) continue;
            double t = img.at<uint8_t>(r, c) / 255.0;
            p.albedo.at(x, y, 0) = float(ink + (paper - ink) * t);
        }
}

}  // namespace

float SamplePlate::albedo_at(double x, double y) const {
    if (!extent.contains(x, y)) return 0.0f;
    int c = int((x - extent.x0) / (extent.x1 - extent.x0) * albedo.width());
    int r = int((extent.y1 - y) / (extent.y1 - extent.y0) * albedo.height());
    return albedo.at(std::clamp(c, 0, albedo.width() - 1), std::clamp(r, 0, albedo.height() - 1),
                     0);
}

namespace {

cv::Ptr<cv::aruco::CharucoBoard> cv_board(const CharucoSpec& s) {
    return cv::aruco::CharucoBoard::create(
        s.squares_x, s.squares_y, float(s.square_mm), float(s.marker_mm),
        cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50));
}

/// Prints the board over the whole plate and finds where each of its corners lies by
/// detecting it in the print itself (so no convention of OpenCV's board frame leaks in).
void print_board(SamplePlate& p, const CharucoSpec& s, double ink, double paper) {
    auto board = cv_board(s);
    cv::Mat img;
    board->draw(cv::Size(p.albedo.width(), p.albedo.height()), img, 0, 1);
    print(p, img, p.extent.x0, p.extent.y1, ink, paper);
    std::vector<std::vector<cv::Point2f>> marker_corners;
    std::vector<int> marker_ids;
    cv::aruco::detectMarkers(img, board->dictionary, marker_corners, marker_ids);
    std::vector<cv::Point2f> corners;
    std::vector<int> ids;
    if (!marker_ids.empty())
        cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, img, board, corners, ids);
    const double mm = (p.extent.x1 - p.extent.x0) / p.albedo.width();
    p.board = s;
    for (size_t m = 0; m < marker_ids.size(); ++m) {
        PlateRect b{1e9, 1e9, -1e9, -1e9};
        for (const cv::Point2f& q : marker_corners[m]) {
            double x = p.extent.x0 + (q.x + 0.5) * mm, y = p.extent.y1 - (q.y + 0.5) * mm;
            b = {std::min(b.x0, x), std::min(b.y0, y), std::max(b.x1, x), std::max(b.y1, y)};
        }
        p.markers.push_back({marker_ids[m], b});
    }
    for (size_t i = 0; i < ids.size(); ++i) {
        // Snap to the square grid: the print is exact, detection is within a pixel.
        double x = p.extent.x0 + (corners[i].x + 0.5) * mm,
               y = p.extent.y1 - (corners[i].y + 0.5) * mm;
        x = std::round((x - p.extent.x0) / s.square_mm) * s.square_mm + p.extent.x0;
        y = std::round((p.extent.y1 - y) / s.square_mm) * -s.square_mm + p.extent.y1;
        p.corners.push_back({ids[i], x, y});
    }
}

}  // namespace

SamplePlate make_sample_plate(const SamplePlateOptions& o) {
    const double half = o.squares * o.square_mm / 2,
                 half_window = o.window_squares * o.square_mm / 2;
    SamplePlate p = blank(half, half, o.texel_mm, o.frame_albedo);
    print_board(p, {o.squares, o.squares, o.square_mm, o.marker_mm}, o.ink_albedo, o.frame_albedo);
    p.window = PlateRect{-half_window, -half_window, half_window, half_window};
    // The white patch on the bottom border's square left of the middle, inset a little.
    const double inset = 0.05 * o.square_mm;
    PlateRect patch{-o.square_mm + inset, -half + inset, -inset, -half + o.square_mm - inset};
    p.white_patch = patch;
    p.white_albedo = o.white_albedo;
    auto [c0, r0] = to_pixel(p, patch.x0, patch.y1);
    auto [c1, r1] = to_pixel(p, patch.x1, patch.y0);
    for (int y = r0; y < r1; ++y)
        for (int x = c0; x < c1; ++x) p.albedo.at(x, y, 0) = float(o.white_albedo);
    // Corners the window or the patch touch are not chessboard corners any more.
    const double tol = 0.25 * o.square_mm;
    std::erase_if(p.corners, [&](const PlateCorner& c) {
        bool window = std::abs(c.x) < half_window + tol && std::abs(c.y) < half_window + tol;
        bool on_patch = c.x > patch.x0 - tol && c.x < patch.x1 + tol && c.y > patch.y0 - tol &&
                        c.y < patch.y1 + tol;
        return window || on_patch;
    });
    return p;
}

SamplePlate damage_plate(SamplePlate p, const PlateDamage& damage, double paper, double ink) {
    auto fill = [&](const PlateRect& r, double albedo) {
        auto [c0, r0] = to_pixel(p, r.x0, r.y1);
        auto [c1, r1] = to_pixel(p, r.x1, r.y0);
        for (int y = std::max(r0, 0); y < std::min(r1, p.albedo.height()); ++y)
            for (int x = std::max(c0, 0); x < std::min(c1, p.albedo.width()); ++x)
                p.albedo.at(x, y, 0) = float(albedo);
    };
    auto find = [&](int id) -> const PlateMarker* {
        auto it = std::find_if(p.markers.begin(), p.markers.end(),
                               [&](const PlateMarker& m) { return m.id == id; });
        return it == p.markers.end() ? nullptr : &*it;
    };
    for (int id : damage.missing)
        if (const PlateMarker* m = find(id)) fill(m->bounds, paper);
    for (int id : damage.scratched)
        if (const PlateMarker* m = find(id)) {
            const PlateRect& b = m->bounds;
            double h = (b.y1 - b.y0) / 3;
            fill({b.x0, b.y0 + h, b.x1, b.y1 - h}, ink);
        }
    return p;
}

SamplePlate make_charuco_plate(const CharucoSpec& s, double texel_mm) {
    const double w = s.squares_x * s.square_mm, h = s.squares_y * s.square_mm;
    SamplePlate p = blank(w / 2, h / 2, texel_mm, 0.8);
    print_board(p, s, 0.04, 0.8);
    return p;
}

}  // namespace btf
