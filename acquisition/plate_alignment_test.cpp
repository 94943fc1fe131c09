#include "acquisition/plate_alignment.h"

#include <catch2/catch.hpp>
#include <cstdio>
#include <limits>

#include "acquisition/camera_placement.h"
#include "rig/rig_model.h"
#include "simulator/perspective_camera.h"

using namespace btf;

// The alignment's work is bounded (PlateAlignmentOptions::max_samples): past it only the edge
// pixels on every k-th row and column are fitted. With the true intrinsics the view it
// measures stays within a few hundredths of a degree of the true pose, as with every edge
// pixel; only its 1-sigma grows, by about the square root of the pixels left out.
TEST_CASE("plate alignment: a bounded fit on part of the edge pixels measures the view as well") {
    const RigModel rig = load_rig("arm4");
    const CameraModel camera = load_camera_model("default");
    const Surface surface = make_surface("corn:size=64");
    const SamplePlate plate = make_sample_plate();
    const PerspectiveRenderer renderer(&surface, plate, camera.intrinsics, {4, true});
    const SensorRays lens(camera.intrinsics);
    for (double tilt : {0.0, 60.0}) {
        AxisPositions axes;
        axes[Axis::CameraTilt] = tilt;
        axes[Axis::Turntable] = 20;
        axes[Axis::LightTilt] = 30;
        axes[Axis::LightAzimuth] = 100;
        const CameraPlacement placement = place_camera(rig, camera, axes, 7);
        const Image frame = renderer.render(placement.camera, placement.lamp, 7);
        PoseOptions corners_only;
        corners_only.align = false;
        const PoseResult start = estimate_plate_pose(frame, plate, lens, corners_only);
        REQUIRE(start.pose);
        PlateAlignmentOptions every_pixel;
        every_pixel.max_samples = std::numeric_limits<int>::max();
        const auto full = align_plate(frame, plate, lens, *start.pose, every_pixel);
        const auto bounded = align_plate(frame, plate, lens, *start.pose);
        REQUIRE(full);
        REQUIRE(bounded);
        auto error = [&](const PlateAlignment& a) {
            PlatePose p = *start.pose;
            p.rotation = a.rotation;
            p.translation = a.translation;
            return p.view().angle_to(placement.truth.view).degrees().value;
        };
        std::printf(
            "plate alignment at %.0f deg: every edge pixel (%d) %.4f deg off, sigma %.4f; "
            "bounded (%d) %.4f deg off, sigma %.4f\n",
            tilt, full->pixels, error(*full), full->view_sigma_deg, bounded->pixels,
            error(*bounded), bounded->view_sigma_deg);
        INFO("tilt " << tilt);
        CHECK(bounded->pixels * 3 < full->pixels);
        CHECK(error(*full) < 0.05);
        CHECK(error(*bounded) < 0.05);
        CHECK(bounded->view_sigma_deg > full->view_sigma_deg);
        CHECK(bounded->view_sigma_deg < 4 * full->view_sigma_deg);
    }
}
