#include "core/direction.h"

#include <catch2/catch.hpp>

#include "core/error.h"

using namespace btf;

TEST_CASE("Direction: spherical round trip over the hemisphere") {
    for (double t = 0; t <= 90; t += 7.5) {
        for (double p = 0; p < 360; p += 22.5) {
            Direction d = Direction::from_spherical(Degrees(t), Degrees(p));
            CHECK(d.theta_deg().value == Approx(t).margin(1e-9));
            if (t > 0) CHECK(d.phi_deg().value == Approx(p).margin(1e-9));
            CHECK(d.x() * d.x() + d.y() * d.y() + d.z() * d.z() == Approx(1.0));
        }
    }
}

TEST_CASE("Direction: pole has phi 0 and axes follow the conventions") {
    Direction n = Direction::from_spherical(Degrees(0), Degrees(123));
    CHECK(n.phi().value == 0.0);
    CHECK(n.z() == Approx(1.0));
    Direction east = Direction::from_spherical(Degrees(90), Degrees(0));
    CHECK(east.x() == Approx(1.0));
    Direction north = Direction::from_spherical(Degrees(90), Degrees(90));
    CHECK(north.y() == Approx(1.0));
    CHECK(Direction(0, -1, 0).phi_deg().value == Approx(270.0));
}

TEST_CASE("Direction: normalises and rejects zero vectors") {
    Direction d(0, 0, 5);
    CHECK(d.z() == 1.0);
    CHECK_THROWS_AS(Direction(0, 0, 0), Error);
}

TEST_CASE("Direction: angle between directions is accurate near zero") {
    Direction a = Direction::from_spherical(Degrees(30), Degrees(10));
    Direction b = Direction::from_spherical(Degrees(30), Degrees(10 + 1e-6));
    double expected = 1e-6 * std::sin(30 * std::numbers::pi / 180);
    CHECK(a.angle_to(b).degrees().value == Approx(expected).epsilon(1e-3));
    CHECK(Direction(1, 0, 0).angle_to(Direction(0, 0, 1)).degrees().value == Approx(90.0));
}

TEST_CASE("angle wrapping") {
    CHECK(wrap_degrees_360(-30) == Approx(330));
    CHECK(wrap_degrees_360(720) == 0.0);
    CHECK(wrap_degrees_180(270) == Approx(-90));
    CHECK(wrap_degrees_180(180) == Approx(180));
}
