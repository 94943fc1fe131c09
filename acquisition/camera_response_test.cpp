#include "acquisition/camera_response.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>

#include "acquisition/perspective_capture.h"
#include "core/srgb.h"
#include "rig/rig_model.h"
#include "simulator/renderer.h"
#include "tests/btf_command.h"

using namespace btf;

namespace {

AxisPositions axes_at(double view_theta) {
    AxisPositions a;
    a[Axis::CameraTilt] = view_theta;
    a[Axis::Turntable] = 35;
    a[Axis::LightTilt] = 40;
    a[Axis::LightAzimuth] = 200;
    return a;
}

double psnr(const Image& a, const Image& b, const Image& mask) {
    double se = 0, peak = 0;
    size_t n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (mask.at(x, y, 0) < 0.5) continue;
            for (int c = 0; c < a.channels(); ++c) {
                double d = a.at(x, y, c) - b.at(x, y, c);
                se += d * d;
                peak = std::max(peak, double(std::abs(b.at(x, y, c))));
                ++n;
            }
        }
    return 10 * std::log10(peak * peak / (se / double(n)));
}

std::string fmt_series(const std::string& dir, int i) {
    char name[32];
    std::snprintf(name, sizeof name, "/series_%03d.png", i);
    return " " + dir + name;
}

}  // namespace

TEST_CASE(
    "camera response: Debevec calibration of an sRGB camera recovers the simulated curve and its "
    "captures match the ideal render") {
    auto dir = test::scratch_dir("camera_response");
    const RigModel rig = load_rig("arm4");
    CameraModel camera = load_camera_model("default-srgb");
    Surface surface = make_surface("corn:size=64");
    SamplePlate plate = make_sample_plate();
    PerspectiveRenderer renderer(&surface, plate, camera.intrinsics, {4, true});

    // The calibration series: the plate at 30 deg, eight exposures a stop apart.
    const std::vector<double> exposures = {1.0 / 16, 1.0 / 8, 1.0 / 4, 1.0 / 2, 1, 2, 4, 8};
    CameraResponse response =
        recover_camera_response(response_series(camera, exposures, 21), exposures);

    // The truth: code z holds srgb(signal + black level); the response recovers the signal.
    const double black = camera.sensor.black_level;
    auto truth = [&](int z) { return srgb_to_linear(float(z) / 255.0f) - black; };
    double worst = 0;
    for (int z = 40; z <= 240; ++z)
        for (int c = 0; c < 3; ++c) {
            double expected = truth(z) / truth(128);
            double got = response[size_t(z)][size_t(c)] / response[128][size_t(c)];
            worst = std::max(worst, std::abs(got / expected - 1));
        }
    std::printf("camera response: worst relative error over codes 40..240: %.2f %%\n", 100 * worst);
    CHECK(worst < 0.05);

    // Stored in camera.yaml and read back, the response linearises an sRGB capture.
    camera.response = response;
    save_camera_model(dir / "camera.yaml", camera);
    CameraModel stored = load_camera_model((dir / "camera.yaml").string());
    REQUIRE(stored.response.size() == 256);
    CHECK(stored.response[200][1] == Approx(response[200][1]).epsilon(1e-5));

    RenderOptions ro;
    ro.size = 32;
    ro.spp = 256;
    Renderer ideal(surface, ro);
    CameraPlacement pl = place_camera(rig, camera, axes_at(45), 5);
    std::vector<ExposureFrame> capture = take_series(renderer, camera, pl, {}, 5);
    Image reference = ideal.render(pl.truth.view, pl.truth.light, 3);
    ProcessedCapture calibrated = process_capture(capture, stored, plate, rig, axes_at(45), 32, 32);
    REQUIRE(calibrated.problem.empty());
    // The codes taken as linear: the tone curve is left in.
    CameraModel as_linear = stored;
    as_linear.sensor.encoding = PixelEncoding::Linear;
    as_linear.sensor.bits = 12;
    ProcessedCapture raw = process_capture(capture, as_linear, plate, rig, axes_at(45), 32, 32);
    REQUIRE(raw.problem.empty());
    double with_response = psnr(calibrated.texture, reference, calibrated.mask);
    double without = psnr(raw.texture, reference, raw.mask);
    std::printf(
        "camera response: 8-bit sRGB capture at 45 deg: %.2f dB with the recovered response, "
        "%.2f dB with the codes taken as linear\n",
        with_response, without);
    CHECK(with_response > without + 6);
    CHECK(with_response > 30);
}

TEST_CASE(
    "camera response: btf calibrate render-series then response writes camera.yaml or exits 2 "
    "for mismatched exposures") {
    auto dir = test::scratch_dir("camera_response_cli");
    const std::string series = (dir / "series").string();
    auto r = test::run_btf("calibrate render-series -q -o " + series +
                           " --camera-model default-srgb --exposures 0.0625,0.25,1,4,8");
    INFO(r.output);
    REQUIRE(r.status == 0);
    std::string images;
    for (int i = 0; i < 5; ++i) images += fmt_series(series, i);
    r = test::run_btf("calibrate response -q" + images + " --exposures 0.0625,0.25,1,4,8 -o " +
                      (dir / "srgb.yaml").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("camera response from 5 exposures"));
    CameraModel m = load_camera_model((dir / "srgb.yaml").string());
    REQUIRE(m.response.size() == 256);
    const double black = m.sensor.black_level;
    for (int z : {64, 160, 224}) {
        double expected =
            (srgb_to_linear(float(z) / 255.0f) - black) / (srgb_to_linear(128.0f / 255.0f) - black);
        CHECK(m.response[size_t(z)][1] / m.response[128][1] == Approx(expected).epsilon(0.06));
    }
    r = test::run_btf("calibrate response -q" + images + " --exposures 1,2 -o " +
                      (dir / "bad.yaml").string());
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("--exposures") && Catch::Contains("2 values for 5"));
    CHECK_FALSE(std::filesystem::exists(dir / "bad.yaml"));
}
