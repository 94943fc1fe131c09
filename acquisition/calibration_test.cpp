#include "acquisition/calibration.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "core/error.h"
#include "tests/btf_command.h"

using namespace btf;

TEST_CASE("calibration: ChArUco views recover the simulated intrinsics") {
    CameraModel camera = load_camera_model("default");
    const Intrinsics& t = camera.intrinsics;
    for (uint64_t seed : {1, 3}) {
        CalibrationResult r = calibrate_simulated(camera, 10, seed);
        const Intrinsics& k = r.intrinsics;
        const double aspect_error = k.fy / k.fx / (t.fy / t.fx) - 1;
        std::printf(
            "calibration (seed %d): %zu views, RMS %.3f px, fx %.1f (true %.1f, %+.3f %%), fy %.1f "
            "(%+.3f %%), aspect %+.3f %%, cx %.1f (%.1f) cy %.1f (%.1f) k1 %.4f (%.4f)\n",
            int(seed), r.used.size(), r.rms_px, k.fx, t.fx, 100 * (k.fx / t.fx - 1), k.fy,
            100 * (k.fy / t.fy - 1), 100 * aspect_error, k.cx, t.cx, k.cy, t.cy, k.k1, t.k1);
        INFO("seed " << seed);
        CHECK(r.rms_px < 0.5);
        CHECK(std::abs(k.fx / t.fx - 1) < 0.005);
        CHECK(std::abs(k.fy / t.fy - 1) < 0.005);
        // What the plate's pose needs most: an aspect error e tilts a view at theta by about
        // e / sin(theta) (0.05 % gives 0.16 degrees at 10 degrees).
        CHECK(std::abs(aspect_error) < 0.0005);
    }
}

TEST_CASE("calibration: too few board views is an input error naming them") {
    CameraModel camera = load_camera_model("default");
    const CharucoSpec board = kCalibrationBoard;
    std::vector<Image> views = calibration_views(camera, board, 2, 3);
    views.push_back(Image(camera.intrinsics.width, camera.intrinsics.height, 3, 0.2f));
    CHECK_THROWS_WITH(calibrate_charuco(views, {"a.exr", "b.exr", "blank.exr"}, board),
                      Catch::Contains("2 usable board views of 3") && Catch::Contains("blank.exr"));
}

TEST_CASE("calibration: btf calibrate camera writes camera.yaml, or exits 2 with too few boards") {
    // Under the build tree: two builds' suites running at once must not share it.
    const auto dir = test::scratch_dir("calibrate_cli");
    const std::string d = dir.string();
    auto r = test::run_btf("calibrate render-board -q --views 6 --seed 4 -o " + d + "/boards");
    REQUIRE(r.status == 0);
    r = test::run_btf("calibrate camera " + d + "/boards/board_000.exr " + d +
                      "/boards/board_001.exr -o " + d + "/few.yaml");
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("2 usable board views of 2 (need at least 5)"));
    CHECK_FALSE(std::filesystem::exists(dir / "few.yaml"));
    r = test::run_btf("calibrate camera " + d + "/boards/board_00*.exr -o " + d + "/camera.yaml");
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("RMS reprojection error"));
    CameraModel m = load_camera_model(d + "/camera.yaml");
    REQUIRE(m.calibration_rms_px);
    CHECK(*m.calibration_rms_px < 0.5);
    CHECK(m.calibration_views == 6);
    CHECK(std::abs(m.intrinsics.fx / load_camera_model("default").intrinsics.fx - 1) < 0.005);
    std::filesystem::remove_all(dir);
}
