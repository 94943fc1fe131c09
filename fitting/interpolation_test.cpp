#include "fitting/interpolation.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "core/error.h"

using namespace btf;

namespace {

struct RingSpec {
    double theta;
    int count;
    double offset;
};

std::vector<Direction> rings(const std::vector<RingSpec>& spec) {
    std::vector<Direction> d;
    for (const RingSpec& r : spec)
        for (int i = 0; i < r.count; ++i)
            d.push_back(Direction::from_spherical(Degrees(r.theta),
                                                  Degrees(r.offset + 360.0 * i / r.count)));
    return d;
}

// DESIGN.md's tensortextures-777 rings and the Bonn 81-direction layout.
std::vector<Direction> views_37() {
    return rings({{0, 1, 0}, {15, 6, 0}, {30, 6, 30}, {45, 8, 0}, {60, 8, 22.5}, {75, 8, 0}});
}
std::vector<Direction> lights_21() {
    return rings({{0, 1, 0}, {25, 4, 45}, {50, 8, 0}, {75, 8, 22.5}});
}
std::vector<Direction> bonn_81() {
    return rings({{0, 1, 0}, {15, 6, 0}, {30, 12, 0}, {45, 18, 0}, {60, 20, 0}, {75, 24, 0}});
}

double interpolate(const SphericalTriangulation& t, const std::vector<double>& f,
                   const Direction& d) {
    const InterpolationWeights w = t.weights(d);
    double v = 0, sum = 0;
    for (int k = 0; k < w.count; ++k) {
        REQUIRE(w.weight[k] >= 0);
        v += w.weight[k] * f[size_t(w.index[k])];
        sum += w.weight[k];
    }
    REQUIRE(sum == Approx(1.0).epsilon(1e-9));
    return v;
}

}  // namespace

TEST_CASE("Triangulations of the sampling presets are complete Delaunay meshes") {
    for (const auto& samples : {views_37(), lights_21(), bonn_81()}) {
        SphericalTriangulation t(samples);
        const int n = int(samples.size());
        // The outer ring is the hull: a triangulation has 2n − 2 − h triangles.
        const int hull = int(t.boundary().size());
        CHECK(int(t.triangles().size()) == 2 * n - 2 - hull);
        // No sample strictly inside any triangle's circumcircle (in the projection plane).
        std::vector<std::array<double, 2>> p;
        for (const Direction& d : samples)
            p.push_back({d.theta().value * std::cos(d.phi().value),
                         d.theta().value * std::sin(d.phi().value)});
        for (const auto& tri : t.triangles()) {
            const auto &a = p[tri[0]], &b = p[tri[1]], &c = p[tri[2]];
            CHECK((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]) > 0);
            for (int i = 0; i < n; ++i) {
                if (i == tri[0] || i == tri[1] || i == tri[2]) continue;
                // In-circle determinant, positive when p[i] is inside.
                double m[3][3];
                for (int k = 0; k < 3; ++k) {
                    const auto& q = p[tri[k]];
                    const double dx = q[0] - p[i][0], dy = q[1] - p[i][1];
                    m[k][0] = dx, m[k][1] = dy, m[k][2] = dx * dx + dy * dy;
                }
                const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                                   m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                                   m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
                CHECK(det < 1e-9);
            }
        }
    }
}

TEST_CASE("Interpolation is exact at the samples") {
    for (const auto& samples : {views_37(), lights_21(), bonn_81()}) {
        SphericalTriangulation t(samples);
        for (int i = 0; i < int(samples.size()); ++i) {
            const InterpolationWeights w = t.weights(samples[size_t(i)]);
            double at_i = 0;
            for (int k = 0; k < w.count; ++k)
                if (w.index[k] == i) at_i += w.weight[k];
            CHECK(at_i == Approx(1.0).margin(1e-9));
        }
    }
}

TEST_CASE("Interpolation is continuous inside and outside the sampled cap") {
    const std::vector<Direction> samples = views_37();
    SphericalTriangulation t(samples);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<double> f(samples.size());
    for (double& v : f) v = u(rng);
    // Random great-circle walks from near the normal out to 89° in small steps: a jump in
    // the interpolant would show as a change far above the Lipschitz bound of the mesh.
    const double step = 1e-3;  // radians
    double worst = 0;
    for (int walk = 0; walk < 40; ++walk) {
        const double phi = 2 * M_PI * u(rng), tilt = 0.3 * (u(rng) - 0.5);
        double prev = interpolate(t, f, Direction::from_spherical(Radians(0.01), Radians(phi)));
        for (double th = 0.01 + step; th < 89 * M_PI / 180; th += step) {
            const double v = interpolate(
                t, f, Direction::from_spherical(Radians(th), Radians(phi + tilt * th)));
            worst = std::max(worst, std::abs(v - prev));
            prev = v;
        }
    }
    // The finest triangles have edges of ~15° = 0.26 rad: slopes stay below ~1/0.26 × 2.
    CHECK(worst < 10 * step);
    CHECK(worst > 0);
}

TEST_CASE("Outside the cap the weights are those of the nearest boundary point") {
    SphericalTriangulation t(views_37());
    // Beyond the 75° ring, between the samples at φ = 0 and φ = 45 (ids 29 and 30).
    const InterpolationWeights w = t.weights(Direction::from_spherical(Degrees(85), Degrees(20)));
    REQUIRE(w.count == 2);
    CHECK(std::min(w.index[0], w.index[1]) == 29);
    CHECK(std::max(w.index[0], w.index[1]) == 30);
    CHECK(w.weight[0] + w.weight[1] == Approx(1.0));
    // At the horizon straight beyond a sample: that sample alone.
    const InterpolationWeights s = t.weights(Direction::from_spherical(Degrees(89), Degrees(0)));
    double at29 = 0;
    for (int k = 0; k < s.count; ++k)
        if (s.index[k] == 29) at29 += s.weight[k];
    CHECK(at29 == Approx(1.0).margin(1e-9));
}

TEST_CASE("Degenerate sample sets interpolate sensibly or fail clearly") {
    SphericalTriangulation one({Direction::from_spherical(Degrees(30), Degrees(0))});
    InterpolationWeights w = one.weights(Direction::from_spherical(Degrees(60), Degrees(90)));
    CHECK(w.count == 1);
    CHECK(w.weight[0] == 1.0);
    SphericalTriangulation two({Direction::from_spherical(Degrees(10), Degrees(0)),
                                Direction::from_spherical(Degrees(50), Degrees(0))});
    w = two.weights(Direction::from_spherical(Degrees(30), Degrees(0)));
    REQUIRE(w.count == 2);
    CHECK(w.weight[0] == Approx(0.5).epsilon(0.05));
    const Direction d = Direction::from_spherical(Degrees(20), Degrees(10));
    CHECK_THROWS_AS(SphericalTriangulation({d, d}), InputError);
}
