#include "acquisition/rectification.h"

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "acquisition/perspective_capture.h"
#include "acquisition/radiometry.h"
#include "rig/rig_model.h"
#include "simulator/renderer.h"
#include "tests/btf_command.h"

using namespace btf;

namespace {

struct Bench {
    RigModel rig = load_rig("arm4");
    CameraModel camera = load_camera_model("default");
    Surface surface = make_surface("corn:size=64");
    SamplePlate plate = make_sample_plate();
    PerspectiveRenderer renderer{&surface, plate, camera.intrinsics, {4, true}};
    /// A sensor integrates its pixels: 16 rays each keep the simulator's own Monte-Carlo
    /// noise below what is measured.
    PerspectiveRenderer fine_renderer{&surface, plate, camera.intrinsics, {16, true}};
    /// The reference must be converged: at 16 rays per texel the ideal render of this
    /// surface is itself only ~32 dB from its limit at oblique views.
    RenderOptions ideal_options = [] {
        RenderOptions o;
        o.size = 32;
        o.spp = 256;
        return o;
    }();
    Renderer ideal{surface, ideal_options};
};

AxisPositions axes_for(double view_theta, double tau, double light_theta, double light_az) {
    AxisPositions a;
    a[Axis::CameraTilt] = view_theta;
    a[Axis::Turntable] = tau;
    a[Axis::LightTilt] = light_theta;
    a[Axis::LightAzimuth] = light_az;
    return a;
}

double psnr_in_mask(const Image& a, const Image& b, const Image& mask, double* coverage = nullptr) {
    double se = 0, peak = 0;
    size_t n = 0, valid = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (mask.at(x, y, 0) < 0.5) continue;
            ++valid;
            for (int c = 0; c < a.channels(); ++c) {
                double d = a.at(x, y, c) - b.at(x, y, c);
                se += d * d;
                peak = std::max(peak, double(std::abs(b.at(x, y, c))));
                ++n;
            }
        }
    if (coverage) *coverage = double(valid) / double(mask.pixel_count());
    return n ? 10 * std::log10(peak * peak / (se / double(n))) : 0;
}

}  // namespace

// The issue asks for 35 dB up to 60 deg. Bicubic lookups under the area filter, the pose
// aligned on the whole print, a frame integrated with 16 rays per pixel and a converged
// reference reach 39.2 / 39.3 / 38.3 / 35.5 dB at 0 / 30 / 45 / 60 deg. At 75 deg (reported,
// no bar in the issue) the markers' cells are 1-2 px: with the dictionary's full error
// correction every turntable angle tried finds the plate (the default lost 5 of 6), and the
// rectified window reaches 29.6 / 31.6 / 30.4 / 28.9 dB at turntable 0 / 45 / 90 / 135
// (median 30.0; 29.2 with the corners' pose alone, 27.5 before that, when found at all), the
// camera's own resolution across the foreshortened axis (about 1.5 px per texel) being the
// limit.
TEST_CASE("rectification: a perspective capture matches the ideal render up to 60 deg") {
    Bench b;
    struct Case {
        double theta, tau;
        uint64_t seed;
    };
    std::vector<double> grazing;
    for (Case c : {Case{0, 35, 7},
                   {30, 35, 37},
                   {45, 35, 52},
                   {60, 35, 67},
                   {75, 0, 82},
                   {75, 45, 127},
                   {75, 90, 172},
                   {75, 135, 217}}) {
        AxisPositions cmd = axes_for(c.theta, c.tau, 40, 200);
        const uint64_t seed = c.seed;
        CameraPlacement truth = place_camera(b.rig, b.camera, cmd, seed);
        SeriesOptions series;
        auto frames = take_series(b.fine_renderer, b.camera, truth, series, seed);
        ProcessedCapture cap = process_capture(frames, b.camera, b.plate, b.rig, cmd, 32, 32);
        INFO("theta " << c.theta << " turntable " << c.tau << ": " << cap.problem);
        REQUIRE(cap.problem.empty());
        Image ideal = b.ideal.render(truth.truth.view, truth.truth.light, 3);
        double coverage = 0;
        double psnr = psnr_in_mask(cap.texture, ideal, cap.mask, &coverage);
        double view_err = cap.view.angle_to(truth.truth.view).degrees().value;
        double light_err = cap.light.angle_to(truth.truth.light).degrees().value;
        std::printf(
            "rectification theta=%g turntable=%g: PSNR %.2f dB in mask (%.0f %% valid), view "
            "error %.3f deg, light error %.3f deg, %d frames, filter %d x %d, marker rms %.3f px\n",
            c.theta, c.tau, psnr, 100 * coverage, view_err, light_err, int(frames.size()),
            cap.filter_samples[0], cap.filter_samples[1], cap.pose->reprojection_rms_px);
        CHECK(view_err < 0.25);
        if (c.theta <= 60) {
            CHECK(psnr >= (c.theta <= 45 ? 37.0 : 35.0));  // the 35 dB
            CHECK(coverage > 0.9);
        } else {
            grazing.push_back(psnr);
        }
    }
    std::sort(grazing.begin(), grazing.end());
    std::printf(
        "rectification theta=75: PSNR min %.2f median %.2f max %.2f dB over %zu turntable "
        "angles\n",
        grazing.front(), 0.5 * (grazing[1] + grazing[2]), grazing.back(), grazing.size());
    CHECK(grazing.front() > 24.0);
}

TEST_CASE("radiometry: the white reference removes a 10 % lamp drift") {
    Bench b;
    AxisPositions cmd = axes_for(30, 80, 50, 20);
    double mean[2] = {0, 0};
    int k = 0;
    for (double drift : {1.0, 1.1}) {
        CameraPlacement truth = place_camera(b.rig, b.camera, cmd, 11, drift);
        SeriesOptions series;
        series.exposures = {0.5, 2.0};
        auto frames = take_series(b.renderer, b.camera, truth, series, 11 + uint64_t(k));
        ProcessedCapture cap = process_capture(frames, b.camera, b.plate, b.rig, cmd, 32, 32);
        REQUIRE(cap.problem.empty());
        for (size_t i = 0; i < cap.texture.size(); ++i) mean[k] += cap.texture.values()[i];
        CHECK(cap.lamp_irradiance == Approx(b.camera.rig.lamp_irradiance * drift).epsilon(0.01));
        ++k;
    }
    double change = std::abs(mean[1] / mean[0] - 1);
    std::printf("radiometry: 10 %% lamp drift leaves %.3f %% after normalisation\n", 100 * change);
    CHECK(change < 0.005);
}

TEST_CASE(
    "rectification: a plate out of view or an overexposed series is a missing sample with the "
    "reason") {
    Bench b;
    AxisPositions cmd = axes_for(30, 0, 40, 200);
    CameraPlacement truth = place_camera(b.rig, b.camera, cmd, 5);
    SECTION("plate out of view") {
        truth.camera = look_at_origin(truth.camera.centre, Eigen::Vector3d(0, 0, -1), 12, 0, 0);
        auto frames = take_series(b.renderer, b.camera, truth, {}, 5);
        ProcessedCapture cap = process_capture(frames, b.camera, b.plate, b.rig, cmd, 32, 32);
        CHECK_THAT(cap.problem, Catch::Contains("plate not found"));
        CHECK(cap.texture.empty());
    }
    SECTION("blurred (out of focus) plate") {
        auto frames = take_series(b.renderer, b.camera, truth, {}, 5);
        for (ExposureFrame& f : frames) {
            // A defocus the size of a marker's bit (a 9 x 9 box, twice).
            for (int pass = 0; pass < 2; ++pass) {
                Image src = f.frame;
                for (int y = 0; y < src.height(); ++y)
                    for (int x = 0; x < src.width(); ++x)
                        for (int c = 0; c < 3; ++c) {
                            float sum = 0;
                            int n = 0;
                            for (int dy = -4; dy <= 4; ++dy)
                                for (int dx = -4; dx <= 4; ++dx) {
                                    int xx = std::clamp(x + dx, 0, src.width() - 1),
                                        yy = std::clamp(y + dy, 0, src.height() - 1);
                                    sum += src.at(xx, yy, c);
                                    ++n;
                                }
                            f.frame.at(x, y, c) = sum / float(n);
                        }
            }
        }
        ProcessedCapture cap = process_capture(frames, b.camera, b.plate, b.rig, cmd, 32, 32);
        CHECK_THAT(cap.problem, Catch::Contains("plate not found"));
        CHECK(cap.texture.empty());
    }
    SECTION("overexposed series") {
        SeriesOptions series;
        series.exposures = {400, 800};
        auto frames = take_series(b.renderer, b.camera, truth, series, 5);
        ProcessedCapture cap = process_capture(frames, b.camera, b.plate, b.rig, cmd, 32, 32);
        CHECK_THAT(cap.problem, Catch::Contains("overexposed"));
        CHECK(cap.texture.empty());
    }
}

// At 80 deg (the rig's limit) interpolateCornersCharuco finds too few chessboard corners;
// the markers' own corners start the pose and the print's alignment measures it (it was a
// missing sample before the alignment).
TEST_CASE(
    "perspective capture: btf capture --camera simulated-perspective fills a dataset, an 80 deg "
    "view measured too") {
    auto dir = test::scratch_dir("perspective_capture");
    std::ofstream(dir / "tiny.yaml")
        << "name: tiny\nviews: [{theta_deg: 30, count: 1}, {theta_deg: 80, count: 1}]\n"
           "lights: [{theta_deg: 40, count: 1}]\n";
    auto r = test::run_btf(
        "capture -q --no-rig --camera simulated-perspective --camera-model default "
        "--surface corn:size=64 --size 16 --spp 1 --camera-attempts 1 --sampling " +
        (dir / "tiny.yaml").string() + " -o " + (dir / "ds").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    std::ifstream in(dir / "ds" / "dataset.yaml");
    std::string manifest((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK_THAT(manifest, Catch::Contains("simulated-perspective: corn"));
    CHECK_THAT(manifest, Catch::Contains("status: captured"));
    CHECK_THAT(manifest, Catch::Contains("summary: {captured: 2, missing: 0"));
    Image img = read_image(dir / "ds" / "images" / "v000_l000.exr");
    CHECK(img.width() == 16);
    // The measured directions are off the nominal ones by the rig's mounting errors: verify
    // says how far, and warns once that exceeds 1 deg (the fit assumes the sampling grid).
    r = test::run_btf("dataset verify -q " + (dir / "ds").string());
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("achieved vs nominal directions: camera mean"));
    CHECK_THAT(r.output, !Catch::Contains("warning:"));
    std::ofstream(dir / "offset.yaml")
        << "intrinsics: {width: 640, height: 480, fx: 2900, fy: 2894, cx: 322.5, cy: 237.0, "
           "k1: -0.12, k2: 0.08, p1: 0.0006, p2: -0.0004}\nrig: {tilt_offset_deg: 1.8}\n";
    r = test::run_btf("capture -q --no-rig --camera simulated-perspective --camera-model " +
                      (dir / "offset.yaml").string() +
                      " --surface corn:size=64 --size 16 --spp 1 --camera-attempts 1 --sampling " +
                      (dir / "tiny.yaml").string() + " -o " + (dir / "ds_offset").string());
    REQUIRE(r.status == 0);
    r = test::run_btf("dataset verify -q " + (dir / "ds_offset").string());
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("warning: 1 of 1 captured samples were taken more than "
                                         "1.00 deg from their pair's nominal directions"));
    r = test::run_btf(
        "capture -q --no-rig --camera simulated-perspective --camera-model nope.yaml --sampling " +
        (dir / "tiny.yaml").string() + " -o " + (dir / "ds2").string());
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("nope.yaml"));
}
