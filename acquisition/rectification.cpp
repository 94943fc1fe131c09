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

#include "acquisition/plate_alignment.h"
#include "core/srgb.h"

namespace btf {

namespace {

/// What the markers and corners are found on: the frame's luminance as a display would show
/// it (sRGB, normalised to its 99.5th percentile), in 8 bits for the marker detector and
/// unquantised for the corners' sub-pixel refinement.
struct DetectionImages {
    cv::Mat gray, fine;
};

DetectionImages detection_images(const Image& frame) {
    const int w = frame.width(), h = frame.height(), ch = frame.channels();
    std::vector<float> lum(frame.pixel_count());
    for (size_t i = 0; i < lum.size(); ++i) {
        float s = 0;
        for (int c = 0; c < std::min(ch, 3); ++c) s += frame.data()[i * size_t(ch) + size_t(c)];
        lum[i] = s / float(std::min(ch, 3));
    }
    std::vector<float> sorted = lum;
    auto k = sorted.begin() + std::ptrdiff_t(double(sorted.size() - 1) * 0.995);
    std::nth_element(sorted.begin(), k, sorted.end());
    const float scale = *k > 0 ? 1.0f / *k : 1.0f;
    DetectionImages out{cv::Mat(h, w, CV_8UC1), cv::Mat(h, w, CV_32FC1)};
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float v =
                255.0f * linear_to_srgb(std::clamp(lum[size_t(y) * size_t(w) + size_t(x)] * scale,
                                                   0.0f, 1.0f));
            out.fine.at<float>(y, x) = v;
            out.gray.at<uint8_t>(y, x) = uint8_t(std::lround(v));
        }
    return out;
}

cv::Mat camera_matrix(const Intrinsics& k) {
    return (cv::Mat_<double>(3, 3) << k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
}

cv::Mat dist_coeffs(const Intrinsics& k) {
    return (cv::Mat_<double>(1, 5) << k.k1, k.k2, k.p1, k.p2, k.k3);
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

namespace {

/// One attempt at the pose, the markers decoded with `error_correction` of the dictionary's
/// capacity (OpenCV's errorCorrectionRate).
PoseResult estimate_with(const DetectionImages& frame, const SamplePlate& plate,
                         const Intrinsics& k, int min_markers, int min_corners, double max_rms_px,
                         double error_correction, bool marker_fallback) {
    PoseResult result;
    const cv::Mat& gray = frame.gray;
    auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
    auto params = cv::aruco::DetectorParameters::create();
    params->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
    params->errorCorrectionRate = error_correction;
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
    // Too few chessboard corners (at grazing views interpolateCornersCharuco loses most):
    // the markers' own corners start the pose instead, for the print's alignment to refine
    // and check (they sit a little off where a foreshortened edge blurs them).
    const bool from_markers = int(object.size()) < min_corners;
    if (from_markers) {
        if (!marker_fallback || int(ids.size()) < std::max(min_markers, 4)) {
            result.problem =
                fmt::format("{} plate corners found (need {})", object.size(), min_corners);
            return result;
        }
        for (size_t m = 0; m < ids.size(); ++m) {
            auto pm = std::find_if(plate.markers.begin(), plate.markers.end(),
                                   [&](const PlateMarker& q) { return q.id == ids[m]; });
            if (pm == plate.markers.end()) continue;
            const PlateRect& b = pm->bounds;
            // OpenCV's order: the marker's top left, top right, bottom right, bottom left
            // (the print's top is +y).
            const std::array<cv::Point3f, 4> outline{
                cv::Point3f(float(b.x0), float(b.y1), 0), cv::Point3f(float(b.x1), float(b.y1), 0),
                cv::Point3f(float(b.x1), float(b.y0), 0), cv::Point3f(float(b.x0), float(b.y0), 0)};
            for (int c = 0; c < 4; ++c) {
                object.push_back(outline[size_t(c)]);
                image.push_back(corners[m][size_t(c)] - cv::Point2f(0.5f, 0.5f));
            }
        }
    }
    cv::Mat rvec, tvec;
    if (!cv::solvePnP(object, image, K, D, rvec, tvec, false, cv::SOLVEPNP_IPPE) ||
        !cv::solvePnP(object, image, K, D, rvec, tvec, true, cv::SOLVEPNP_ITERATIVE)) {
        result.problem = "the plate pose could not be solved from the markers";
        return result;
    }
    auto rms_of = [&](const std::vector<cv::Point2f>& points, const cv::Mat& r, const cv::Mat& t) {
        std::vector<cv::Point2f> reprojected;
        cv::projectPoints(object, r, t, K, D, reprojected);
        double se = 0;
        for (size_t i = 0; i < points.size(); ++i) {
            cv::Point2f d = reprojected[i] - points[i];
            se += d.x * d.x + d.y * d.y;
        }
        return std::sqrt(se / double(points.size()));
    };
    if (!from_markers) {
        // Each corner again on the unquantised frame, with a window that stays clear of the
        // markers' edges beside it (seen foreshortened they come within a few pixels, and
        // interpolateCornersCharuco's window then reaches them), and the pose again; kept
        // when the corners agree better with the plate (at the most grazing views the
        // smallest window can lose a corner).
        std::vector<cv::Point2f> refined = image;
        const double gap = (s.square_mm - s.marker_mm) / 2;
        const cv::Mat& fine = frame.fine;
        std::vector<cv::Point3f> around(5);
        std::vector<cv::Point2f> at;
        for (size_t i = 0; i < object.size(); ++i) {
            around[0] = object[i];
            int q = 1;
            for (auto [dx, dy] : {std::pair{1.0, 0.0}, {-1.0, 0.0}, {0.0, 1.0}, {0.0, -1.0}})
                around[size_t(q++)] =
                    cv::Point3f(object[i].x + float(dx * gap), object[i].y + float(dy * gap), 0.0f);
            cv::projectPoints(around, rvec, tvec, K, D, at);
            double d = 1e9;
            for (size_t m = 1; m < at.size(); ++m) d = std::min(d, double(cv::norm(at[m] - at[0])));
            const int half = std::clamp(int(d - 0.5), 2, 12);
            std::vector<cv::Point2f> pt{refined[i]};
            cv::cornerSubPix(
                fine, pt, cv::Size(half, half), cv::Size(-1, -1),
                cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
            refined[i] = pt[0];
        }
        cv::Mat r2 = rvec.clone(), t2 = tvec.clone();
        if (cv::solvePnP(object, refined, K, D, r2, t2, true, cv::SOLVEPNP_ITERATIVE) &&
            rms_of(refined, r2, t2) < rms_of(image, rvec, tvec)) {
            image = std::move(refined);
            rvec = r2;
            tvec = t2;
            for (size_t i = 0; i < image.size(); ++i) pose.corners_px[i] = {image[i].x, image[i].y};
        }
    }
    cv::Mat R;
    cv::Rodrigues(rvec, R);
    cv::cv2eigen(R, pose.rotation);
    cv::cv2eigen(tvec, pose.translation);
    pose.reprojection_rms_px = rms_of(image, rvec, tvec);
    pose.from_marker_corners = from_markers;
    // The markers' corners are looser (a start for the alignment, which checks the result).
    const double rms_limit = max_rms_px * (from_markers ? 3 : 1);
    if (pose.reprojection_rms_px > rms_limit) {
        result.problem = fmt::format(
            "plate {}corners disagree with the plate (reprojection RMS {:.2f} px over {:.2f}): "
            "a blurred or damaged plate",
            from_markers ? "marker " : "", pose.reprojection_rms_px, rms_limit);
        return result;
    }
    if (pose.camera_centre().z() <= 0) {
        result.problem = "the pose puts the camera below the plate";
        return result;
    }
    result.pose = std::move(pose);
    return result;
}

}  // namespace

PoseResult estimate_plate_pose(const Image& frame, const SamplePlate& plate, const SensorRays& lens,
                               const PoseOptions& o) {
    const Intrinsics& k = lens.intrinsics();
    if (frame.width() != k.width || frame.height() != k.height)
        return {std::nullopt, fmt::format("frame is {} x {}, the camera model {} x {}",
                                          frame.width(), frame.height(), k.width, k.height)};
    const DetectionImages images = detection_images(frame);
    // Markers decoded with OpenCV's default correction (60 % of the dictionary's capacity)
    // and with the full capacity; the pose on more corners is kept. At grazing views a
    // marker's cells are 1-2 px across and one misread bit is common (at 75 degrees the
    // default loses the plate at most turntable angles, or keeps too few corners); full
    // correction also misreads a marker now and then, putting corners where the plate has
    // none, which the reprojection check refuses: hence both.
    PoseResult first =
        estimate_with(images, plate, k, o.min_markers, o.min_corners, o.max_rms_px, 0.6, o.align);
    PoseResult second =
        estimate_with(images, plate, k, o.min_markers, o.min_corners, o.max_rms_px, 1.0, o.align);
    PoseResult best;
    if (!second.pose || !first.pose) {
        best = second.pose ? second : first;
    } else {
        // Chessboard corners before marker corners, then more of them.
        auto rank = [](const PlatePose& q) {
            return q.from_marker_corners ? q.marker_ids.size() : 1000 + q.corners_px.size();
        };
        const size_t a = rank(*first.pose), b = rank(*second.pose);
        best = a != b
                   ? (a > b ? first : second)
                   : (first.pose->reprojection_rms_px <= second.pose->reprojection_rms_px ? first
                                                                                          : second);
    }
    if (!best.pose || !o.align) return best;
    // The corners alone leave the view a few tenths of a degree uncertain square on (the
    // tilt shows only through perspective) and now and then over a degree off at grazing
    // views (a corner pulled by a foreshortened marker edge); the whole print fixes both.
    PoseResult out;
    std::optional<PlateAlignment> fit = align_plate(frame, plate, lens, *best.pose);
    if (!fit) {
        out.problem =
            "the plate's print could not be aligned to the frame (too little of it in "
            "view, or no fit)";
        return out;
    }
    PlatePose aligned = *best.pose;
    aligned.rotation = fit->rotation;
    aligned.translation = fit->translation;
    aligned.aligned_pixels = fit->pixels;
    aligned.alignment_iterations = fit->iterations;
    aligned.alignment_residual = fit->residual_rms;
    aligned.view_sigma_deg = fit->view_sigma_deg;
    const double shift = aligned.view().angle_to(best.pose->view()).degrees().value;
    if (shift > o.max_alignment_shift_deg) {
        out.problem = fmt::format(
            "the print's alignment moves the view {:.2f} deg from the corners' pose (over {:.2f}): "
            "a damaged plate or a wrong marker",
            shift, o.max_alignment_shift_deg);
        return out;
    }
    if (aligned.alignment_residual > o.max_alignment_residual) {
        out.problem = fmt::format(
            "the plate's print fits the frame only to {:.3f} (over {:.3f}): a blurred or damaged "
            "plate",
            aligned.alignment_residual, o.max_alignment_residual);
        return out;
    }
    if (aligned.view_sigma_deg > o.max_view_sigma_deg) {
        out.problem = fmt::format(
            "the view is uncertain to {:.3f} deg (1 sigma, over {:.3f}): too little of the plate "
            "in view",
            aligned.view_sigma_deg, o.max_view_sigma_deg);
        return out;
    }
    if (aligned.camera_centre().z() <= 0) {
        out.problem = "the pose puts the camera below the plate";
        return out;
    }
    out.pose = std::move(aligned);
    return out;
}

Rectified rectify(const Image& frame, const Intrinsics& k, const PlatePose& pose,
                  const PlateRect& region, int width, int height) {
    const double tx = (region.x1 - region.x0) / width, ty = (region.y1 - region.y0) / height;
    // The supersampling: at most half a pixel between samples along each of the texture's
    // axes (the largest footprint at the region's corners and centre); at grazing views the
    // foreshortened axis needs a fraction of the other's.
    double extent_x = 0, extent_y = 0;
    for (double fx : {0.0, 0.5, 1.0})
        for (double fy : {0.0, 0.5, 1.0}) {
            Eigen::Vector3d p(region.x0 + fx * (region.x1 - region.x0),
                              region.y0 + fy * (region.y1 - region.y0), 0);
            Eigen::Vector2d a = project(k, pose, p);
            extent_x =
                std::max(extent_x, (project(k, pose, p + Eigen::Vector3d(tx, 0, 0)) - a).norm());
            extent_y =
                std::max(extent_y, (project(k, pose, p + Eigen::Vector3d(0, ty, 0)) - a).norm());
        }
    const int nx = std::clamp(int(std::ceil(2 * extent_x)), 1, 32);
    const int ny = std::clamp(int(std::ceil(2 * extent_y)), 1, 32);
    // Where each sample of the nx x ny grid per texel falls in the (distorted) frame, and
    // whether the bicubic interpolation there has its whole 4 x 4 support inside the frame
    // (with 1/64 px to spare for OpenCV's fixed-point coordinates).
    const int sw = width * nx, sh = height * ny;
    cv::Mat map_x(sh, sw, CV_32FC1), map_y(sh, sw, CV_32FC1), inside_f(sh, sw, CV_32FC1);
    const double fw = frame.width(), fh = frame.height();
    tbb::parallel_for(0, sh, [&](int j) {
        float* mx = map_x.ptr<float>(j);
        float* my = map_y.ptr<float>(j);
        float* in = inside_f.ptr<float>(j);
        for (int i = 0; i < sw; ++i) {
            Eigen::Vector3d p(region.x0 + (i + 0.5) / nx * tx, region.y1 - (j + 0.5) / ny * ty, 0);
            Eigen::Vector2d uv = project(k, pose, p);
            mx[i] = float(uv.x());
            my[i] = float(uv.y());
            const double m = 1.0 / 64;
            in[i] = std::floor(uv.x() - m) >= 1 && std::floor(uv.x() + m) <= fw - 3 &&
                            std::floor(uv.y() - m) >= 1 && std::floor(uv.y() + m) <= fh - 3
                        ? 1.0f
                        : 0.0f;
        }
    });
    // Bicubic interpolation keeps the detail a bilinear one blurs away; the area reduction
    // is the box filter over each texel's footprint (no aliasing at grazing angles). A sample
    // whose interpolation reaches past the frame voids its texel.
    const int ch = frame.channels();
    cv::Mat src(frame.height(), frame.width(), CV_32FC(ch), const_cast<float*>(frame.data()));
    cv::Mat warped;
    cv::remap(src, warped, map_x, map_y, cv::INTER_CUBIC, cv::BORDER_CONSTANT, cv::Scalar::all(0));
    cv::Mat texels, coverage;
    cv::resize(warped, texels, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    cv::resize(inside_f, coverage, cv::Size(width, height), 0, 0, cv::INTER_AREA);
    Rectified out;
    out.samples = {nx, ny};
    out.image = Image(width, height, ch);
    out.mask = Image(width, height, 1);
    for (int j = 0; j < height; ++j) {
        const float* t = texels.ptr<float>(j);
        const float* c = coverage.ptr<float>(j);
        for (int i = 0; i < width; ++i) {
            const bool valid = c[i] > 1 - 1e-4f;
            out.mask.at(i, j, 0) = valid ? 1.0f : 0.0f;
            for (int q = 0; q < ch; ++q)
                out.image.at(i, j, q) = valid ? t[size_t(i) * size_t(ch) + size_t(q)] : 0.0f;
        }
    }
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
