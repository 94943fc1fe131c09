#include "acquisition/perspective_camera.h"

#include <catch2/catch.hpp>
#include <cstdio>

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
        {{Degrees(45), 2, Degrees(10)}});
    PerspectiveSimOptions po;
    po.surface = "corn:size=32,rows=6,kernels=7";
    po.size = 16;
    po.spp = 4;  // a sensor integrates its pixels: one ray each aliases the corners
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
        if (e.view_requested.theta_deg().value > 3) {
            CHECK(measured < 0.25);
            max_measured = std::max(max_measured, measured);
        } else {
            CHECK(measured < 1.0);
            max_pole = std::max(max_pole, measured);
        }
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
