#include "simulator/perspective_camera.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>

#include "core/error.h"

using namespace btf;

TEST_CASE("camera model: camera.yaml round-trips and names bad fields") {
    CameraModel m = load_camera_model("default");
    m.calibration_rms_px = 0.21;
    m.calibration_views = 12;
    auto dir = std::filesystem::temp_directory_path() / "btf_camera_model_test";
    std::filesystem::create_directories(dir);
    save_camera_model(dir / "camera.yaml", m);
    CameraModel r = load_camera_model((dir / "camera.yaml").string());
    CHECK(r.intrinsics.fx == Approx(m.intrinsics.fx));
    CHECK(r.intrinsics.k1 == Approx(m.intrinsics.k1));
    CHECK(r.rig.camera_roll_deg == Approx(m.rig.camera_roll_deg));
    CHECK(*r.calibration_rms_px == Approx(0.21));
    std::ofstream(dir / "bad.yaml")
        << "intrinsics: {width: 640, height: 480, fx: -3, fy: 1, cx: 0, cy: 0}\n";
    CHECK_THROWS_WITH(load_camera_model((dir / "bad.yaml").string()), Catch::Contains("fx"));
    std::ofstream(dir / "typo.yaml")
        << "intrinsics: {width: 640, height: 480, fx: 3, fy: 1, cx: 0, cy: 0, k9: 1}\n";
    CHECK_THROWS_WITH(load_camera_model((dir / "typo.yaml").string()), Catch::Contains("k9"));
    CHECK_THROWS_AS(load_camera_model("no-such-camera"), InputError);
    std::filesystem::remove_all(dir);
}

TEST_CASE("perspective camera: the sensor clips, quantises and vignettes") {
    CameraModel m = load_camera_model("default");
    Image flat(m.intrinsics.width, m.intrinsics.height, 1, 0.5f);
    Image a = expose(flat, m, 1.0, 3), b = expose(flat, m, 1.0, 3), over = expose(flat, m, 10.0, 3);
    CHECK(a.values() == b.values());
    float centre = a.at(int(m.intrinsics.cx), int(m.intrinsics.cy), 0);
    float corner = a.at(0, 0, 0);
    CHECK(centre == Approx(0.5 + m.sensor.black_level).margin(0.01));
    CHECK(corner < 0.9 * centre);                                           // vignetting
    CHECK(over.at(int(m.intrinsics.cx), int(m.intrinsics.cy), 0) == 1.0f);  // full well
    float levels = 4095.0f;
    CHECK(std::abs(centre * levels - std::round(centre * levels)) < 1e-3);
}

TEST_CASE("perspective camera: the plate is seen where the pinhole model puts it") {
    CameraModel m = load_camera_model("default");
    m.intrinsics.k1 = m.intrinsics.k2 = m.intrinsics.p1 = m.intrinsics.p2 = 0;
    SamplePlate plate = make_charuco_plate({5, 5, 10, 7});
    PerspectiveRenderer r(nullptr, plate, m.intrinsics, {4, false});
    CameraPose pose = look_at_origin(Eigen::Vector3d(0, 0, 600), Eigen::Vector3d(0, -1, 0));
    Image img = r.render(pose, LampState{}, 1);
    // The board (50 mm) spans 50 / 600 * fx pixels around the principal point; outside, black.
    double half = 25.0 / 600.0 * m.intrinsics.fx;
    int cx = int(m.intrinsics.cx), cy = int(m.intrinsics.cy);
    CHECK(img.at(cx + int(half) + 3, cy, 0) == 0.0f);
    CHECK(img.at(cx + int(half) - 3, cy + int(half) - 3, 0) > 0.0f);
    CHECK(img.at(cx - int(half) - 3, cy, 0) == 0.0f);
}
