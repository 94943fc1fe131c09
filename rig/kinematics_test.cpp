#include "rig/kinematics.h"

#include <catch2/catch.hpp>

#include <random>

#include "core/sampling.h"

using namespace btf;

namespace {

AxisPositions at(double tau, double cam, double lambda, double light) {
    AxisPositions p;
    p[Axis::Turntable] = tau;
    p[Axis::CameraTilt] = cam;
    p[Axis::LightAzimuth] = lambda;
    p[Axis::LightTilt] = light;
    return p;
}

ViewLight pair(double tv, double pv, double tl, double pl) {
    return {Direction::from_spherical(Degrees(tv), Degrees(pv)),
            Direction::from_spherical(Degrees(tl), Degrees(pl))};
}

bool inside(const RigModel& rig, const AxisPositions& p) {
    for (Axis a : kAllAxes)
        if (!rig.axis(a).contains(p[a])) return false;
    return true;
}

// Every branch is inside the limits and maps back onto the target.
void check_branches(const RigModel& rig, const ViewLight& target,
                    const std::vector<AxisPositions>& branches) {
    for (const auto& b : branches) {
        INFO(to_string(b));
        CHECK(inside(rig, b));
        ViewLight back = forward_kinematics(rig, b);
        CHECK(back.view.angle_to(target.view).value < 1e-9);
        CHECK(back.light.angle_to(target.light).value < 1e-9);
    }
}

}  // namespace

TEST_CASE("forward kinematics: a sample azimuth phi appears at world azimuth phi + tau") {
    RigModel rig = load_rig("arm4");
    ViewLight vl = forward_kinematics(rig, at(30, 45, 100, 20));
    CHECK(vl.view.theta_deg().value == Approx(45));
    CHECK(vl.view.phi_deg().value == Approx(330));
    CHECK(vl.light.theta_deg().value == Approx(20));
    CHECK(vl.light.phi_deg().value == Approx(70));

    rig.camera_azimuth_deg = 90;
    vl = forward_kinematics(rig, at(-45, 10, 0, 0));
    CHECK(vl.view.phi_deg().value == Approx(135));
    CHECK(vl.light.theta_deg().value == Approx(0).margin(1e-12));
}

TEST_CASE("inverse kinematics: turntable branches at tau and tau +- 360 inside the limits") {
    RigModel rig = load_rig("arm4");
    ViewLight t = pair(30, 90, 50, 45);
    auto b = inverse_kinematics(rig, t);
    REQUIRE(b.size() == 2);
    CHECK(b[0][Axis::Turntable] == Approx(-90));
    CHECK(b[1][Axis::Turntable] == Approx(270));
    CHECK(b[0][Axis::CameraTilt] == Approx(30));
    CHECK(b[0][Axis::LightAzimuth] == Approx(315));  // 45 + (-90) mod 360
    CHECK(b[1][Axis::LightAzimuth] == Approx(315));
    CHECK(b[0][Axis::LightTilt] == Approx(50));
    check_branches(rig, t, b);

    // phi_v = 0: tau = 0 and both ends of the range.
    t = pair(45, 0, 50, 90);
    b = inverse_kinematics(rig, t);
    REQUIRE(b.size() == 3);
    CHECK(b[0][Axis::Turntable] == Approx(-360));
    CHECK(b[1][Axis::Turntable] == Approx(0));
    CHECK(b[2][Axis::Turntable] == Approx(360));
    check_branches(rig, t, b);

    // The light azimuth lands on 0 = 360: both ends of its range are branches.
    t = pair(45, 90, 50, 90);
    b = inverse_kinematics(rig, t);
    REQUIRE(b.size() == 4);
    check_branches(rig, t, b);
}

TEST_CASE(
    "inverse kinematics: free turntable at theta_v = 0 and free light azimuth at theta_l = 0") {
    RigModel rig = load_rig("arm4");
    ViewLight t = pair(0, 0, 50, 45);
    auto b = inverse_kinematics(rig, t);
    // tau every 7.5 deg over [-360, 360]; at tau = -45 and 315 lambda = 0 = 360 gives two.
    CHECK(b.size() == 97 + 2);
    check_branches(rig, t, b);

    t = pair(30, 90, 0, 0);
    b = inverse_kinematics(rig, t);
    CHECK(b.size() == 2 * 49);  // two turntable branches x lambda every 7.5 deg over [0, 360]
    check_branches(rig, t, b);

    b = inverse_kinematics(rig, t, IkOptions{90});
    CHECK(b.size() == 2 * 5);
    CHECK(at_pole(t.light));
    CHECK_FALSE(at_pole(t.view));
}

TEST_CASE("inverse kinematics: pairs beyond the tilt limits are unreachable") {
    RigModel rig = load_rig("arm4");
    CHECK(inverse_kinematics(rig, pair(82, 10, 30, 0)).empty());  // camera_tilt max 80
    CHECK(inverse_kinematics(rig, pair(30, 10, 86, 0)).empty());  // light_tilt max 85
    CHECK(inverse_kinematics(rig, pair(80, 10, 85, 0)).size() == 2);

    // A narrower turntable leaves one branch, or none.
    rig.axis(Axis::Turntable).min_deg = -100;
    rig.axis(Axis::Turntable).max_deg = 100;
    CHECK(inverse_kinematics(rig, pair(30, 90, 50, 45)).size() == 1);
    CHECK(inverse_kinematics(rig, pair(30, 180, 50, 45)).empty());
}

TEST_CASE("inverse kinematics: a tilt axis spanning both sides gives far-side branches") {
    RigModel rig = load_rig("arm4");
    rig.axis(Axis::CameraTilt).min_deg = -80;
    ViewLight t = pair(30, 90, 50, 45);
    auto b = inverse_kinematics(rig, t);
    REQUIRE(b.size() == 4);
    int negative = 0;
    for (const auto& p : b) negative += p[Axis::CameraTilt] < 0;
    CHECK(negative == 2);
    check_branches(rig, t, b);
}

TEST_CASE("kinematics round trips over the default sampling and random directions") {
    RigModel rig = load_rig("arm4");
    Sampling s = load_sampling("tensortextures-777");
    for (const auto& v : s.views)
        for (const auto& l : s.lights) {
            ViewLight t{v.direction, l.direction};
            auto b = inverse_kinematics(rig, t);
            CHECK_FALSE(b.empty());
            check_branches(rig, t, b);
        }

    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> u(0, 1);
    for (int i = 0; i < 200; ++i) {
        AxisPositions p = at(-360 + 720 * u(rng), 80 * u(rng), 360 * u(rng), 85 * u(rng));
        ViewLight t = forward_kinematics(rig, p);
        auto b = inverse_kinematics(rig, t);
        // The position we started from is one of the branches.
        bool found = false;
        for (const auto& q : b) {
            double err = 0;
            for (int k = 0; k < kAxisCount; ++k) err = std::max(err, std::abs(q.deg[k] - p.deg[k]));
            found = found || err < 1e-6;
        }
        INFO(to_string(p));
        CHECK(found);
        check_branches(rig, t, b);
    }
}

TEST_CASE("move_time is the coordinated move between axis positions") {
    RigModel rig = load_rig("arm4");
    // Camera tilt alone by 40 deg: 20 deg/s, 40 deg/s^2 -> ramps 0.5 s each (10 deg), 1.5 s cruise.
    CHECK(move_time(rig, at(0, 0, 0, 0), at(0, 40, 0, 0)) == Approx(2.5));
    CHECK(move_time(rig, at(0, 40, 0, 0), at(0, 0, 0, 0)) == Approx(2.5));
    CHECK(move_time(rig, at(5, 5, 5, 5), at(5, 5, 5, 5)) == 0);
    CHECK(home_positions(rig) == at(-360, 0, 0, 0));  // every home switch at the minimum
}
