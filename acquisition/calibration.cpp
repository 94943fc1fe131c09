#include "acquisition/calibration.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "core/error.h"
#include "core/srgb.h"
#include "simulator/random.h"

namespace btf {

namespace {

cv::Mat to_gray8(const Image& img) {
    cv::Mat out(img.height(), img.width(), CV_8UC1);
    const int ch = img.channels(), n = std::min(ch, 3);
    std::vector<float> lum(img.pixel_count());
    for (size_t i = 0; i < lum.size(); ++i) {
        float s = 0;
        for (int c = 0; c < n; ++c) s += img.data()[i * size_t(ch) + size_t(c)];
        lum[i] = s / float(n);
    }
    std::vector<float> sorted = lum;
    auto k = sorted.begin() + std::ptrdiff_t(double(sorted.size() - 1) * 0.995);
    std::nth_element(sorted.begin(), k, sorted.end());
    float scale = *k > 0 ? 1.0f / *k : 1.0f;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            out.at<uint8_t>(y, x) = uint8_t(std::lround(
                255.0f *
                linear_to_srgb(std::clamp(lum[size_t(y) * size_t(img.width()) + size_t(x)] * scale,
                                          0.0f, 1.0f))));
    return out;
}

}  // namespace

CalibrationResult calibrate_charuco(const std::vector<Image>& images,
                                    const std::vector<std::string>& names, const CharucoSpec& s,
                                    int min_views) {
    if (images.empty()) throw InputError("calibrate", "no images given");
    auto dict = cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
    auto board = cv::aruco::CharucoBoard::create(s.squares_x, s.squares_y, float(s.square_mm),
                                                 float(s.marker_mm), dict);
    auto params = cv::aruco::DetectorParameters::create();
    CalibrationResult out;
    std::vector<cv::Mat> all_corners, all_ids;
    const cv::Size size(images.front().width(), images.front().height());
    for (size_t i = 0; i < images.size(); ++i) {
        const std::string& name = names.at(i);
        if (images[i].width() != size.width || images[i].height() != size.height)
            throw InputError(name,
                             fmt::format("is {} x {}, the first image {} x {}", images[i].width(),
                                         images[i].height(), size.width, size.height));
        cv::Mat gray = to_gray8(images[i]);
        std::vector<std::vector<cv::Point2f>> markers;
        std::vector<int> ids;
        cv::aruco::detectMarkers(gray, dict, markers, ids, params);
        std::vector<cv::Point2f> corners;
        std::vector<int> corner_ids;
        if (!ids.empty())
            cv::aruco::interpolateCornersCharuco(markers, ids, gray, board, corners, corner_ids);
        if (corner_ids.size() < 8) {
            out.skipped.push_back(
                fmt::format("{} ({} markers, {} corners)", name, ids.size(), corner_ids.size()));
            continue;
        }
        // cornerSubPix reports the corner between pixels i - 1 and i at i (see rectification).
        for (auto& c : corners) c -= cv::Point2f(0.5f, 0.5f);
        all_corners.push_back(cv::Mat(corners).clone());
        all_ids.push_back(cv::Mat(corner_ids).clone());
        out.used.push_back(name);
    }
    if (int(out.used.size()) < min_views) {
        std::string skipped;
        for (const std::string& sk : out.skipped) skipped += (skipped.empty() ? "" : ", ") + sk;
        throw InputError(
            "calibrate",
            fmt::format("{} usable board views of {} (need at least {}){}{}", out.used.size(),
                        images.size(), min_views, skipped.empty() ? "" : "; unusable: ", skipped));
    }
    cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D = cv::Mat::zeros(1, 5, CV_64F);
    std::vector<cv::Mat> rvecs, tvecs;
    cv::Mat std_in, std_ex, per_view;
    out.rms_px = cv::aruco::calibrateCameraCharuco(all_corners, all_ids, board, size, K, D, rvecs,
                                                   tvecs, std_in, std_ex, per_view,
                                                   cv::CALIB_FIX_K2 | cv::CALIB_FIX_K3);
    for (int i = 0; i < per_view.rows; ++i) out.per_view_rms_px.push_back(per_view.at<double>(i));
    Intrinsics& k = out.intrinsics;
    k.width = size.width;
    k.height = size.height;
    k.fx = K.at<double>(0, 0);
    k.fy = K.at<double>(1, 1);
    k.cx = K.at<double>(0, 2);
    k.cy = K.at<double>(1, 2);
    k.k1 = D.at<double>(0);
    k.k2 = D.at<double>(1);
    k.p1 = D.at<double>(2);
    k.p2 = D.at<double>(3);
    k.k3 = D.at<double>(4);
    return out;
}

CameraModel with_calibration(CameraModel base, const CalibrationResult& calibration) {
    base.intrinsics = calibration.intrinsics;
    base.calibration_rms_px = calibration.rms_px;
    base.calibration_views = int(calibration.used.size());
    return base;
}

CalibrationResult calibrate_charuco_files(const std::vector<std::filesystem::path>& files,
                                          const CharucoSpec& board, int min_views) {
    std::vector<Image> images;
    std::vector<std::string> names;
    for (const auto& f : files) {
        images.push_back(read_image(f));
        names.push_back(f.string());
    }
    return calibrate_charuco(images, names, board, min_views);
}

std::vector<Image> calibration_views(const CameraModel& camera, const CharucoSpec& board, int count,
                                     uint64_t seed) {
    PerspectiveRenderer renderer(nullptr, make_charuco_plate(board), camera.intrinsics, {4, false});
    std::vector<Image> out;
    const double deg = std::numbers::pi / 180.0;
    for (int i = 0; i < count; ++i) {
        Rng rng(hash_combine(seed, uint64_t(i)));
        // Every fourth view nearly square-on (tilt under 8 degrees): there the squares' shape
        // pins the aspect ratio fx / fy, which a tilted view confuses with foreshortening (and
        // which the plate's pose needs: 0.08 % of aspect error tilts a 10 degree view by
        // 0.26 degrees). The others tilted 30-55 degrees all round: through a long lens only
        // strong foreshortening tells the focal length from the distance. At about the rig's
        // distance, so the board fills the frame and its corners reach the image's edges.
        const bool square_on = i % 4 == 0;
        double theta =
            (square_on ? 8 * rng.uniform_double() : 30 + 25 * rng.uniform_double()) * deg;
        double phi = (360.0 * i / count + 20 * rng.uniform_double()) * deg;
        double dist = camera.rig.camera_distance_mm * (0.9 + 0.3 * rng.uniform_double());
        Eigen::Vector3d centre =
            dist * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                                   std::cos(theta));
        double roll = 360 * rng.uniform_double();
        CameraPose pose =
            look_at_origin(centre, Eigen::Vector3d(0, 0, -1), 4 * (rng.uniform_double() - 0.5),
                           4 * (rng.uniform_double() - 0.5), roll);
        LampState lamp;
        lamp.position = camera.rig.lamp_distance_mm * Eigen::Vector3d(0.3, 0.2, 0.93).normalized();
        Image radiance = renderer.render(pose, lamp, hash_combine(seed, 1000 + uint64_t(i)));
        out.push_back(expose(radiance, camera, 2.5, hash_combine(seed, 2000 + uint64_t(i))));
    }
    return out;
}

CalibrationResult calibrate_simulated(const CameraModel& camera, int count, uint64_t seed) {
    const std::vector<Image> boards = calibration_views(camera, kCalibrationBoard, count, seed);
    std::vector<std::string> names;
    for (size_t i = 0; i < boards.size(); ++i) names.push_back(fmt::format("board {}", i));
    return calibrate_charuco(boards, names, kCalibrationBoard);
}

}  // namespace btf
