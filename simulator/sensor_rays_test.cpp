#include "simulator/sensor_rays.h"

#include <catch2/catch.hpp>
#include <cmath>

#include "core/error.h"

using namespace btf;

namespace {

/// Where a normalised ray lands on the sensor through the lens (pixel centres at integers).
Eigen::Vector2d pixel_of(const Intrinsics& k, const Eigen::Vector2d& ray) {
    const auto d = distort(k, ray.x(), ray.y());
    return {k.fx * d[0] + k.cx, k.fy * d[1] + k.cy};
}

/// A lens far stronger than the rig's, so the checks see the distortion.
Intrinsics strong_lens() {
    Intrinsics k;
    k.width = 64;
    k.height = 48;
    k.fx = 60;
    k.fy = 62;
    k.cx = 31.2;
    k.cy = 24.7;
    k.k1 = -0.12;
    k.k2 = 0.03;
    k.k3 = -0.004;
    k.p1 = 0.002;
    k.p2 = -0.003;
    return k;
}

}  // namespace

TEST_CASE("sensor rays: every pixel corner's ray goes back through the lens onto that corner") {
    const Intrinsics k = strong_lens();
    const SensorRays rays(k);
    double worst = 0;
    for (int j = 0; j <= k.height; ++j)
        for (int i = 0; i <= k.width; ++i) {
            const Eigen::Vector2d p = pixel_of(k, rays.corner(i, j));
            worst = std::max(worst, (p - Eigen::Vector2d(i - 0.5, j - 0.5)).norm());
        }
    CHECK(worst < 1e-9);
    // The lens bends the rays: the corner ray is not the pinhole's.
    const Eigen::Vector2d pinhole((-0.5 - k.cx) / k.fx, (-0.5 - k.cy) / k.fy);
    CHECK((rays.corner(0, 0) - pinhole).norm() > 0.01);
}

TEST_CASE(
    "sensor rays: between corners the ray is bilinear and lands within a hundredth of a pixel") {
    const Intrinsics k = strong_lens();
    const SensorRays rays(k);
    // At a corner exactly the corner's ray; at a pixel centre, close to the exact inverse.
    CHECK((rays.at(9.5, 6.5) - rays.corner(10, 7)).norm() < 1e-12);
    double worst = 0;
    // The sensor spans -0.5 to width - 0.5 (its outer pixels' outer edges).
    for (double v = -0.5; v <= k.height - 0.5; v += 1.37)
        for (double u = -0.5; u <= k.width - 0.5; u += 1.13) {
            const Eigen::Vector2d p = pixel_of(k, rays.at(u, v));
            worst = std::max(worst, (p - Eigen::Vector2d(u, v)).norm());
        }
    CHECK(worst < 0.01);
    CHECK(worst > 0);  // bilinear, not exact: the check can see an error
    // Off the sensor: the nearest edge's ray.
    CHECK((rays.at(-5, -5) - rays.corner(0, 0)).norm() < 1e-12);
    CHECK((rays.at(1e6, 1e6) - rays.corner(k.width, k.height)).norm() < 1e-6);
}

TEST_CASE("sensor rays: a sensor without pixels or focal length is refused by name") {
    Intrinsics k = strong_lens();
    k.width = 0;
    CHECK_THROWS_WITH(SensorRays(k), Catch::Contains("intrinsics") && Catch::Contains("0 x 48"));
    k = strong_lens();
    k.fy = 0;
    CHECK_THROWS_AS(SensorRays(k), InputError);
}
