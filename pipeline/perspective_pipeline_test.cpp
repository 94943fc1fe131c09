#include "pipeline/perspective_pipeline.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "core/image.h"
#include "pipeline/report.h"
#include "tests/btf_command.h"

using namespace btf;

TEST_CASE(
    "perspective pipeline: a TensorTexture from the perspective path is within 1 dB of the ideal "
    "one") {
    auto dir = std::filesystem::path(BTF_BINARY_DIR) / "perspective_pipeline_test";
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "small_sampling.yaml")
        << "name: small\nviews: [{theta_deg: 10, count: 2}, {theta_deg: 35, count: 2}, {theta_deg: "
           "55, count: 2}]\n"
           "lights: [{theta_deg: 45, count: 3}]\n";
    PerspectivePipelineOptions o;
    o.surface = "corn:size=32,rows=6,kernels=7";
    o.sampling = (dir / "small_sampling.yaml").string();
    o.size = 16;
    o.spp = 1;
    o.calibration_views = 10;
    o.view_rank = 4;
    o.light_rank = 2;
    o.out = dir / "out";
    o.quiet = true;
    PerspectivePipelineReport r = run_perspective_pipeline(o);
    std::printf(
        "perspective pipeline: calibration RMS %.3f px (focal %+.3f %%), %d captured %d missing, "
        "view error "
        "mean %.3f max %.3f deg, ranks (%d, %d), held-out PSNR ideal %.2f dB perspective %.2f dB\n",
        r.calibration_rms_px, r.focal_error_percent, r.captured, r.missing, r.mean_view_error_deg,
        r.max_view_error_deg, r.view_rank, r.light_rank, r.ideal_heldout_psnr,
        r.perspective_heldout_psnr);
    // The figures, with the calibrated (not the true) intrinsics: focal within 0.5 %,
    // RMS under 0.5 px, every measured view within 0.25 deg of the true (perturbed) pose.
    CHECK(r.calibration_rms_px < 0.5);
    CHECK(std::abs(r.focal_error_percent) < 0.5);
    CHECK(r.captured == 18);  // views up to 55 deg: none missing
    CHECK(r.missing == 0);
    CHECK(r.max_view_error_deg < 0.25);
    CHECK(r.perspective_heldout_psnr > r.ideal_heldout_psnr - 1.0);
    CHECK(std::filesystem::exists(o.out / "camera.yaml"));

    // One report, the pipeline's, with the camera path's section and every file it links.
    REQUIRE(r.report == o.out / "report.html");
    std::ifstream in(r.report);
    const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    CHECK_THAT(html, Catch::Contains("<h2>Real camera path</h2>") &&
                         Catch::Contains("<h3>Calibration</h3>") &&
                         Catch::Contains("Measured directions against the true (perturbed) pose") &&
                         Catch::Contains("max off nominal") && Catch::Contains("<td>55°</td>"));
    for (const char* must : {"camera_raw_frame.png", "camera_rectified.png", "camera_ideal.png",
                             "camera_error.png", "camera_directions.svg", "camera_residuals.svg"}) {
        INFO(must);
        CHECK(html.find(std::string("src=\"") + must + "\"") != std::string::npos);
    }
    const auto links = linked_files(html);
    CHECK(links.size() >= 6);
    for (const auto& l : links) {
        INFO(l);
        CHECK(std::filesystem::exists(o.out / l));
        if (std::filesystem::is_regular_file(o.out / l))
            CHECK(std::filesystem::file_size(o.out / l) > 0);
    }
    const Image raw = read_image(o.out / "camera_raw_frame.png");
    CHECK(raw.width() == 640);
    CHECK(read_image(o.out / "camera_rectified.png").width() == o.size);
    CHECK(html.find("nan") == std::string::npos);
    CHECK_FALSE(std::filesystem::exists(o.out / "perspective.html"));
}

TEST_CASE(
    "perspective pipeline: btf pipeline --camera perspective with a bad camera model exits 2 and "
    "writes nothing") {
    auto dir = std::filesystem::path(BTF_BINARY_DIR) / "perspective_pipeline_cli_test";
    std::filesystem::remove_all(dir);
    auto r = test::run_btf("pipeline -q --camera perspective --camera-model " +
                           (dir / "nope.yaml").string() + " -o " + (dir / "out").string());
    CHECK(r.status == 2);
    CHECK_THAT(r.output,
               Catch::Contains("nope.yaml") && Catch::Contains("no such camera model file"));
    CHECK_FALSE(std::filesystem::exists(dir / "out"));
}
