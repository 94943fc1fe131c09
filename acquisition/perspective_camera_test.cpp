#include "acquisition/perspective_camera.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "acquisition/calibration.h"
#include "acquisition/capture_runner.h"
#include "core/sampling.h"
#include "dataset/dataset.h"
#include "rig/rig_model.h"
#include "tests/btf_command.h"

using namespace btf;

// The achieved directions of a perspective capture are what the plate's pose measured, not
// what was commanded: the rig's mounting errors (0.3 deg of tilt, -0.4 deg of turntable and
// the axis jitter) put the true pose a few tenths of a degree off the request, and the dataset
// written through the capture runner, read back from disk, must hold the measurement.
TEST_CASE("perspective camera: the dataset records the view and light measured from the pose") {
    auto dir = test::scratch_dir("perspective_measured");
    Sampling sampling = make_ring_sampling(
        "measured", {{Degrees(0), 1, {}}, {Degrees(30), 3, {}}, {Degrees(60), 4, Degrees(20)}},
        {{Degrees(45), 1, Degrees(10)}});
    PerspectiveSimOptions po;
    po.surface = "corn:size=32,rows=6,kernels=7";
    po.size = 16;
    // A sensor integrates its pixels: with few random rays each, the simulator's Monte-Carlo
    // noise moves the corners (at 4 rays the pole's view is off by up to 0.8 deg).
    po.spp = 16;
    PerspectiveSimCamera camera(po, load_rig("arm4"));
    Dataset d = open_capture_dataset(
        make_dataset(dir / "ds", sampling, "none (render-only)", camera.description(), 5,
                     camera.width(), camera.height(), 3),
        false, {});
    CaptureOptions co;
    co.quiet = true;
    co.camera_attempts = 1;
    run_capture(d, {}, camera, nullptr, co);

    Dataset back = read_dataset(dir / "ds");
    std::vector<MeasuredSample> truth = camera.measurements();
    REQUIRE(back.count(SampleStatus::Captured) == sampling.pair_count());
    REQUIRE(truth.size() == sampling.pair_count());
    double max_measured = 0, max_pole = 0, max_commanded = 0, max_light = 0,
           max_light_commanded = 0;
    for (const MeasuredSample& m : truth) {
        const DatasetEntry& e = back.entries.at(m.sample_index);
        REQUIRE(e.status == SampleStatus::Captured);
        const double measured = e.view_achieved.angle_to(m.true_view).degrees().value;
        const double commanded = e.view_requested.angle_to(m.true_view).degrees().value;
        INFO("view " << e.view << " light " << e.light << ": measured " << measured
                     << " deg, commanded " << commanded << " deg off the true view");
        // Seen square on, a planar target's tilt shows only through perspective (the plate
        // spans 8 deg of the field): the pole's pose is the least certain.
        CHECK(measured < 0.25);
        if (e.view_requested.theta_deg().value > 3)
            max_measured = std::max(max_measured, measured);
        else
            max_pole = std::max(max_pole, measured);
        // The manifest's angles are the measurement's, to its 12 digits.
        CHECK(e.view_achieved.angle_to(m.view).degrees().value < 1e-6);
        CHECK(e.light_achieved.angle_to(m.light).degrees().value < 1e-6);
        max_commanded = std::max(max_commanded, commanded);
        if (e.view_requested.theta_deg().value > 3) {  // the pole cannot see the turntable
            max_light =
                std::max(max_light, e.light_achieved.angle_to(m.true_light).degrees().value);
            max_light_commanded = std::max(
                max_light_commanded, e.light_requested.angle_to(m.true_light).degrees().value);
        }
    }
    std::printf(
        "perspective dataset: %zu samples, view error max %.3f deg measured off the pole, %.3f "
        "at the pole (%.3f commanded), light error max %.3f deg measured (%.3f commanded) off "
        "the pole\n",
        truth.size(), max_measured, max_pole, max_commanded, max_light, max_light_commanded);
    // The commanded directions are far enough off that storing them would fail the check.
    CHECK(max_commanded > 0.3);
    CHECK(max_light < 0.25);
    CHECK(max_light_commanded > 0.3);
}

namespace {

/// Captures a small sampling with the simulated perspective camera through the capture
/// runner into DIR/ds and reads the dataset back.
Dataset capture_small(const std::filesystem::path& dir, const PerspectiveSimOptions& po) {
    Sampling sampling = make_ring_sampling("faults", {{Degrees(30), 2, Degrees(15)}},
                                           {{Degrees(45), 1, Degrees(10)}});
    PerspectiveSimCamera camera(po, load_rig("arm4"));
    Dataset d = open_capture_dataset(
        make_dataset(dir / "ds", sampling, "none (render-only)", camera.description(), 9,
                     camera.width(), camera.height(), 3),
        false, [](const std::string&) {});
    CaptureOptions co;
    co.quiet = true;
    co.camera_attempts = 1;
    co.log = [](const std::string&) {};
    run_capture(d, {}, camera, nullptr, co);
    return read_dataset(dir / "ds");
}

PerspectiveSimOptions small_options() {
    PerspectiveSimOptions po;
    po.surface = "corn:size=32,rows=6,kernels=7";
    po.size = 16;
    po.spp = 1;
    return po;
}

/// The markers of the default plate that the window does not hide.
std::vector<int> visible_markers() {
    SamplePlate plate = make_sample_plate();
    std::vector<int> ids;
    for (const PlateMarker& m : plate.markers) {
        const PlateRect& w = *plate.window;
        bool hidden =
            m.bounds.x1 > w.x0 && m.bounds.x0 < w.x1 && m.bounds.y1 > w.y0 && m.bounds.y0 < w.y1;
        if (!hidden) ids.push_back(m.id);
    }
    return ids;
}

void require_all_missing(const Dataset& d, const std::string& why) {
    REQUIRE(d.count(SampleStatus::Missing) == d.entries.size());
    for (const DatasetEntry& e : d.entries) {
        INFO("view " << e.view << " light " << e.light << ": " << e.reason);
        CHECK_THAT(e.reason, Catch::Contains(why));
        CHECK(e.file.empty());
    }
}

}  // namespace

TEST_CASE(
    "perspective camera: damaged or missing markers or a blurred lens or the plate out of view "
    "through the capture runner") {
    auto dir = test::scratch_dir("perspective_faults");
    const std::vector<int> visible = visible_markers();
    REQUIRE(visible.size() >= 12);
    PerspectiveSimOptions po = small_options();
    SECTION("one marker painted over and one scratched: still measured, and right") {
        po.spp = 4;
        po.plate_damage.missing = {visible[0]};
        po.plate_damage.scratched = {visible[5]};
        Dataset d = capture_small(dir, po);
        REQUIRE(d.count(SampleStatus::Captured) == d.entries.size());
        // The truth, from a second camera of the same options (captures are deterministic).
        PerspectiveSimCamera twin(po, load_rig("arm4"));
        for (const DatasetEntry& e : d.entries) {
            CaptureRequest r;
            r.view_dir = e.view_requested;
            r.light_dir = e.light_requested;
            r.seed = d.seed;
            r.sample_index = uint64_t(e.view) * d.sampling.lights.size() + uint64_t(e.light);
            CameraPlacement truth;
            ProcessedCapture p = twin.capture_processed(r, &truth);
            REQUIRE(p.problem.empty());
            CHECK(p.pose->marker_ids.size() + 2 <= visible.size());
            CHECK(e.view_achieved.angle_to(truth.truth.view).degrees().value < 0.25);
        }
    }
    SECTION("all but two markers painted over: missing, with the count") {
        po.plate_damage.missing.assign(visible.begin() + 2, visible.end());
        require_all_missing(capture_small(dir, po), "2 plate markers found (need 3)");
    }
    SECTION("every marker scratched: missing") {
        po.plate_damage.scratched = visible;
        require_all_missing(capture_small(dir, po), "plate not found");
    }
    SECTION("a lens out of focus: missing") {
        po.defocus_px = 6;
        require_all_missing(capture_small(dir, po), "plate not found");
    }
    SECTION("the plate slipped out of view: missing") {
        po.plate_slip_mm = 150;
        require_all_missing(capture_small(dir, po), "plate not found");
    }
}

TEST_CASE(
    "perspective camera: btf capture with a lamp too bright for any exposure records the samples "
    "missing as overexposed") {
    auto dir = test::scratch_dir("perspective_overexposed");
    CameraModel bright = load_camera_model("default");
    bright.rig.lamp_irradiance = 5e4;
    save_camera_model(dir / "bright.yaml", bright);
    std::ofstream(dir / "tiny.yaml")
        << "name: tiny\nviews: [{theta_deg: 30, count: 1}]\nlights: [{theta_deg: 40, count: 1}]\n";
    auto r = test::run_btf(
        "capture -q --no-rig --camera simulated-perspective --camera-model " +
        (dir / "bright.yaml").string() +
        " --surface corn:size=32,rows=6,kernels=7 --size 16 --spp 1 --camera-attempts 1 "
        "--sampling " +
        (dir / "tiny.yaml").string() + " -o " + (dir / "ds").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    Dataset d = read_dataset(dir / "ds");
    require_all_missing(d, "the series is overexposed");
}

// The hardest samples of `btf pipeline --camera perspective` (tensortextures-777 of corn at
// --size 32, 4 rays per pixel, processed with the model calibrated from 10 simulated board
// views, seed 1): the pole, where the corners alone left the view up to 0.30 deg off (square
// on, the plate's tilt shows only through perspective), and the 75 deg samples where one
// corner pulled by a foreshortened marker edge put it 1.31 and 0.18 deg off, and one where
// only 2 chessboard corners were found (missing then; now the markers' corners start the
// pose). Aligning the whole print measures them within a tenth of a degree (the pole's
// remaining error is the calibration's).
TEST_CASE("perspective camera: the pipeline's hardest views are measured within 0.25 deg") {
    auto dir = test::scratch_dir("perspective_hardest");
    const CameraModel truth = load_camera_model("default");
    const CalibrationResult cal = calibrate_simulated(truth, 10, 1);
    save_camera_model(dir / "camera.yaml", with_calibration(truth, cal));
    PerspectiveSimOptions po;
    po.surface = "corn:size=64";
    po.size = 32;
    po.spp = 4;
    po.processing_model = (dir / "camera.yaml").string();
    PerspectiveSimCamera camera(po, load_rig("arm4"));
    const Sampling s = load_sampling("tensortextures-777");
    REQUIRE(s.lights.size() == 21);
    // Sample indices (view * 21 + light) and the old error against the true pose (-1:
    // missing).
    for (auto [index, before] : {std::pair{uint64_t(2), 0.293},
                                 {uint64_t(18), 0.220},
                                 {uint64_t(12), 0.202},
                                 {uint64_t(722), 1.313},
                                 {uint64_t(766), 0.182},
                                 {uint64_t(737), -1.0}}) {
        CaptureRequest r;
        r.view = int(index / s.lights.size());
        r.light = int(index % s.lights.size());
        r.view_dir = s.views[size_t(r.view)].direction;
        r.light_dir = s.lights[size_t(r.light)].direction;
        r.seed = 1;
        r.sample_index = index;
        CameraPlacement placement;
        ProcessedCapture p = camera.capture_processed(r, &placement);
        INFO("sample " << index << " (view " << r.view_dir.to_string() << "): " << p.problem);
        REQUIRE(p.problem.empty());
        const double error = p.view.angle_to(placement.truth.view).degrees().value;
        std::printf(
            "hardest views: sample %d view theta %.0f: measured %.3f deg off the true view (the "
            "corners alone: %.3f), sigma %.3f deg, %d edge pixels\n",
            int(index), r.view_dir.theta_deg().value, error, before, p.pose->view_sigma_deg,
            p.pose->aligned_pixels);
        CHECK(error < 0.25);
        CHECK(p.pose->aligned_pixels > 1000);
        CHECK(p.pose->view_sigma_deg < 0.05);
        if (before < 0) CHECK(p.pose->from_marker_corners);
    }
}
