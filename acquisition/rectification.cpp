#include "acquisition/rectification.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/eigen.hpp>
#include <opencv2/imgproc.hpp>

#include "core/srgb.h"

namespace btf {

namespace {

/// A frame's luminance as 8-bit sRGB, normalised to its 99.5th percentile (markers are
/// detected on what a display would show).
cv::Mat to_gray8(const Image& frame, float exposure_hint = 0) {
    const int w = frame.width(), h = frame.height(), ch = frame.channels();
    std::vector<float> lum(frame.pixel_count());
    for (size_t i = 0; i < lum.size(); ++i) {
        float s = 0;
        for (int c = 0; c < std::min(ch, 3); ++c) s += frame.data()[i * size_t(ch) + size_t(c)];
        lum[i] = s / float(std::min(ch, 3));
    }
    float scale = exposure_hint;
    if (!(scale > 0)) {
        std::vector<float> sorted = lum;
        auto k = sorted.begin() + std::ptrdiff_t(double(sorted.size() - 1) * 0.995);
        std::nth_element(sorted.begin(), k, sorted.end());
        scale = *k > 0 ? 1.0f / *k : 1.0f;
    }
    cv::Mat out(h, w, CV_8UC1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            out.at<uint8_t>(y, x) = uint8_t(std::lround(
                255.0f * linear_to_srgb(std::clamp(lum[size_t(y) * size_t(w) + size_t(x)] * scale,
                                                   0.0f, 1.0f))));
    return out;
}

cv::Mat camera_matrix(const Intrinsics& k) {
    return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat dist_coeffs(const Intrinsics& k) {
    return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
}

/// Bilinear lookup with pixel centres at integers (OpenCV's convention); false outside.
bool sample(const Image& img, double x, double y, float* out) {
    if (x < 0 || y < 0 || x > img.width() - 1 || y > img.height() - 1) return false;
    int x0 = std::min(int(x), img.width() - 2), y0 = std::min(int(y), img.height() - 2);
    x0 = std::max(x0, 0);
    y0 = std::max(y0, 0);
    float a = float(x - x0), b = float(y - y0);
    for (int c = 0; c < img.channels(); ++c) {
        float p00 = img.at(x0, y0, c), p10 = img.at(x0 + 1, y0, c);
        float p01 = img.at(x0, y0 + 1, c), p11 = img.at(x0 + 1, y0 + 1, c);
        out[c] = (1 - b) * ((1 - a) * p00 + a * p10) + b * ((1 - a) * p01 + a * p11);
    }
    return true;
}

}  // namespace

Direction PlatePose::view() const {
    Eigen::Vector3d c = camera_centre();
    return Direction(c.x(), c.y(), c.z());
}

double PlatePose::turntable_deg(double camera_azimuth_deg) const {
    Direction v = view();
    return wrap_degrees_360(camera_azimuth_deg - v.phi_deg().value);
}

Eigen::Vector2d project(const Intrinsics& k, const PlatePose& pose, const Eigen::Vector3d& p) {
    Eigen::Vector3d c = pose.rotation * p + pose.translation;
    auto d = distort(k, c.x() / c.z(), c.y() / c.z());
    return {k.fx * d[0] + k.cx, k.fy * d[1] + k.cy};
}

PoseResult estimate_plate_pose(const Image& frame, const SamplePlate& plate, const Intrinsics& k,
                               int min_markers, int min_corners, double max_rms_px) {
    PoseResult result;
    if (frame.width() != k.width || frame.height() != k.height) {
        result.problem = fmt::format("frame is {} x {}, the camera model {} x {}", frame.width(),
                                     frame.height(), k.width, k.height);
        return result;
    }
    cv::Mat gray = to_gray8(frame);
    auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
    auto params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(gray, dict, corners, ids, params);

    std::vector<cv::Point3f> object;
    std::vector<cv::Point2f> image;
    PlatePose pose;
    pose.marker_ids = ids;
    for (const auto& c : corners)
        for (const auto& q : c) pose.marker_corners_px.push_back({q.x, q.y});
    if (int(ids.size()) < min_markers) {
        result.problem = fmt::format("{} plate markers found (need {})", ids.size(), min_markers);
        return result;
    }
    const CharucoSpec& s = plate.board;
    auto board = cv::aruco::CharucoBoard::create(s.squares_x, s.squares_y, float(s.square_mm),
                                                 float(s.marker_mm), dict);
    cv::Mat K = camera_matrix(k), D = dist_coeffs(k);
    std::vector<cv::Point2f> chess;
    std::vector<int> chess_ids;
    cv::aruco::interpolateCornersCharuco(corners, ids, gray, board, chess, chess_ids, K, D, 2);
    for (size_t i = 0; i < chess_ids.size(); ++i) {
        auto c = std::find_if(plate.corners.begin(), plate.corners.end(),
                              [&](const PlateCorner& pc) { return pc.id == chess_ids[i]; });
        if (c == plate.corners.end()) continue;  // next to the window or the white patch
        object.emplace_back(float(c->x), float(c->y), 0.0f);
        // cornerSubPix puts the corner between pixels i - 1 and i at i, not at i - 0.5 where
        // OpenCV's own pixel-centre convention has it (measured on an exact print of the board).
        chess[i] -= cv::Point2f(0.5f, 0.5f);
        image.push_back(chess[i]);
        pose.corners_px.push_back({chess[i].x, chess[i].y});
    }
    if (int(object.size()) < min_corners) {
        result.problem =
            fmt::format("{} plate corners found (need {})", object.size(), min_corners);
        return result;
    }
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE) ||
        !cv::solvePnP(object, image, K, D, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) {
        result.problem = "the plate pose could not be solved from the markers";
        return result;
    }
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    cv::cv2eigen(R, pose.rotation);
    cv::cv2eigen(tvec, pose.translation);
    std::vector<cv::Point2f> reprojected;
    cv::projectPoints(object, rvec, tvec, K, D, reprojected);
    double se = 0;
    for (size_t i = 0; i < image.size(); ++i) {
        cv::Point2f d = reprojected[i] - image[i];
        se += d.x * d.x + d.y * d.y;
    }
    pose.reprojection_rms_px = std::sqrt(se / double(image.size()));
    if (pose.reprojection_rms_px > max_rms_px) {
        result.problem = fmt::format(
            "plate corners disagree with the plate (reprojection RMS {:.2f} px over {:.2f}): "
            "a blurred or damaged plate",
            pose.reprojection_rms_px, max_rms_px);
        return result;
    }
    if (pose.camera_centre().z() <= 0) {
        result.problem = "the pose puts the camera below the plate";
        return result;
    }
    result.pose = std::move(pose);
    return result;
}

Rectified rectify(const Image& frame, const Intrinsics& k, const PlatePose& pose,
                  const PlateRect& region, int width, int height) {
    const double tx = (region.x1 - region.x0) / width, ty = (region.y1 - region.y0) / height;
    // The area filter's grid: at most half a pixel between samples over the largest texel
    // footprint (checked at the region's corners and centre).
    double extent = 0;
    for (double fx : {0.0, 0.5, 1.0})
        for (double fy : {0.0, 0.5, 1.0}) {
            Eigen::Vector3d p(region.x0 + fx * (region.x1 - region.x0),
                              region.y0 + fy * (region.y1 - region.y0), 0);
            Eigen::Vector2d a = project(k, pose, p);
            extent = std::max({extent, (project(k, pose, p + Eigen::Vector3d(tx, 0, 0)) - a).norm(),
                               (project(k, pose, p + Eigen::Vector3d(0, ty, 0)) - a).norm()});
        }
    const int n = std::clamp(int(std::ceil(2 * extent)), 1, 32);
    Rectified out;
    out.samples_per_side = n;
    out.image = Image(width, height, frame.channels());
    out.mask = Image(width, height, 1);
    const int ch = frame.channels();
    tbb::parallel_for(0, height, [&](int j) {
        std::vector<float> acc(static_cast<size_t>(ch)), s(static_cast<size_t>(ch));
        for (int i = 0; i < width; ++i) {
            std::fill(acc.begin(), acc.end(), 0.0f);
            bool valid = true;
            for (int b = 0; b < n && valid; ++b)
                for (int a = 0; a < n; ++a) {
                    Eigen::Vector3d p(region.x0 + (i + (a + 0.5) / n) * tx,
                                      region.y1 - (j + (b + 0.5) / n) * ty, 0);
                    Eigen::Vector2d uv = project(k, pose, p);
                    if (!sample(frame, uv.x(), uv.y(), s.data())) {
                        valid = false;
                        break;
                    }
                    for (int c = 0; c < ch; ++c) acc[size_t(c)] += s[size_t(c)];
                }
            out.mask.at(i, j, 0) = valid ? 1.0f : 0.0f;
            for (int c = 0; c < ch; ++c)
                out.image.at(i, j, c) = valid ? acc[size_t(c)] / float(n * n) : 0.0f;
        }
    });
    return out;
}

std::vector<uint8_t> draw_detection(const Image& frame, const PlatePose* pose, float exposure) {
    std::vector<uint8_t> rgb = to_srgb8(frame, exposure);
    cv::Mat img(frame.height(), frame.width(), CV_8UC3, rgb.data());
    if (pose) {
        for (size_t m = 0; m < pose->marker_ids.size(); ++m) {
            std::vector<cv::Point> poly;
            for (int c = 0; c < 4; ++c) {
                auto p = pose->marker_corners_px[m * 4 + size_t(c)];
                poly.emplace_back(int(std::lround(p[0])), int(std::lround(p[1])));
            }
            cv::polylines(img, poly, true, cv::Scalar(0, 255, 0), 1);
            cv::putText(img, std::to_string(pose->marker_ids[m]), poly[0], cv::FONT_HERSHEY_SIMPLEX,
                        0.4, cv::Scalar(255, 64, 0), 1);
        }
        for (const auto& p : pose->corners_px)
            cv::drawMarker(img, cv::Point(int(std::lround(p[0])), int(std::lround(p[1]))),
                           cv::Scalar(255, 0, 0), cv::MARKER_CROSS, 6);
    }
    return rgb;
}

}  // namespace btf
