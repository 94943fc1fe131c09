#include "rig/motion.h"

#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <limits>

#include "core/error.h"

using namespace btf;

TEST_CASE("trapezoid: long move reaches the nominal rate (hand-computed)") {
    // 90 degrees at 20 deg/s with 40 deg/s²: ramps 0.5 s and 5 deg each, cruise 80 deg in 4 s.
    TrapezoidProfile p = trapezoid_profile(90, 20, 40);
    CHECK(p.peak_rate == 20);
    CHECK(p.t_accel == Approx(0.5));
    CHECK(p.t_cruise == Approx(4.0));
    CHECK(p.duration() == Approx(5.0));
    CHECK(p.distance_at(0.5) == Approx(5.0));
    CHECK(p.distance_at(2.5) == Approx(45.0));
    CHECK(p.distance_at(5.0) == Approx(90.0));
    CHECK(p.distance_at(4.75) == Approx(90 - 0.5 * 40 * 0.25 * 0.25));
}

TEST_CASE("trapezoid: short move is a triangle") {
    // 4 deg at 20 deg/s, 40 deg/s²: needs 10 deg to reach 20 deg/s, so peak sqrt(4*40)=12.65.
    TrapezoidProfile p = trapezoid_profile(4, 20, 40);
    CHECK(p.t_cruise == 0);
    CHECK(p.peak_rate == Approx(std::sqrt(160.0)));
    CHECK(p.duration() == Approx(2 * std::sqrt(4.0 / 40.0)));
    CHECK(p.distance_at(p.duration() / 2) == Approx(2.0));
}

TEST_CASE("coordinated move: the limiting axis caps rate and acceleration") {
    std::array<AxisDynamics, 2> axes{{{60, 90}, {20, 40}}};
    // Only axis 0 moves: its own limits apply.
    std::array<double, 2> d0{120, 0};
    CHECK(coordinated_move_time(d0, axes) == Approx(120.0 / 60 + 60.0 / 90));
    // Both move 30: u = 1/sqrt2 each, length 30 sqrt2; axis 1 limits rate 20 sqrt2, accel 40 sqrt2.
    std::array<double, 2> d1{30, -30};
    PathLimits l = coordinated_limits(d1, axes);
    CHECK(l.length == Approx(30 * std::sqrt(2.0)));
    CHECK(l.rate == Approx(20 * std::sqrt(2.0)));
    CHECK(l.accel == Approx(40 * std::sqrt(2.0)));
    // Per-axis view: axis 1 runs at 20 deg/s with 40 deg/s²: 30/20 + 20/40 = 2.0 s.
    CHECK(coordinated_move_time(d1, axes) == Approx(2.0));
    std::array<double, 2> none{0, 0};
    CHECK(coordinated_move_time(none, axes) == 0);
}

TEST_CASE("motion: invalid rates, accelerations and distances are input errors naming the value") {
    CHECK_THROWS_MATCHES(trapezoid_profile(10, 0, 40), InputError,
                         Catch::Message("move: rate 0 must be a positive number (check the axes' "
                                        "max_rate_deg_per_min)"));
    CHECK_THROWS_WITH(trapezoid_profile(10, 20, -1), Catch::Contains("acceleration -1"));
    CHECK_THROWS_WITH(trapezoid_profile(std::nan(""), 20, 40), Catch::Contains("distance nan"));
    std::array<AxisDynamics, 2> axes{{{60, 90}, {0, 40}}};
    std::array<double, 2> d{10, 10};
    CHECK_THROWS_AS(coordinated_move_time(d, axes), InputError);
    std::array<double, 2> inf{std::numeric_limits<double>::infinity(), 0};
    CHECK_THROWS_WITH(coordinated_move_time(inf, axes), Catch::Contains("displacement inf"));
}
