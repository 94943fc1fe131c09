#include "fitting/ring_interpolation.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "core/error.h"
#include "fitting/interpolation.h"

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

std::vector<Direction> views_37() {
    return rings({{0, 1, 0}, {15, 6, 0}, {30, 6, 30}, {45, 8, 0}, {60, 8, 22.5}, {75, 8, 0}});
}
std::vector<Direction> lights_21() {
    return rings({{0, 1, 0}, {25, 4, 45}, {50, 8, 0}, {75, 8, 22.5}});
}
std::vector<Direction> bonn_81() {
    return rings({{0, 1, 0}, {15, 6, 0}, {30, 12, 0}, {45, 18, 0}, {60, 20, 0}, {75, 24, 0}});
}
// No pole sample, uneven azimuths on the second ring.
std::vector<Direction> no_pole() {
    std::vector<Direction> d = rings({{20, 5, 10}, {45, 7, 0}});
    for (double phi : {3.0, 50.0, 140.0, 200.0, 290.0})
        d.push_back(Direction::from_spherical(Degrees(70), Degrees(phi)));
    return d;
}

double interpolate(const RingInterpolation& r, const std::vector<double>& f, const Direction& d) {
    const InterpolationWeights w = r.weights(d);
    double v = 0, sum = 0;
    for (int k = 0; k < w.count; ++k) {
        v += w.weight[size_t(k)] * f[size_t(w.index[size_t(k)])];
        sum += w.weight[size_t(k)];
    }
    REQUIRE(sum == Approx(1.0).margin(1e-9));
    return v;
}

// A smooth function of direction with structure in θ and φ (a lobe and a tilt).
double smooth(const Direction& d) {
    const Direction lobe = Direction::from_spherical(Degrees(40), Degrees(70));
    return 0.4 + 0.5 * d.z() + 0.3 * d.x() + 0.2 * std::exp(2 * (d.dot(lobe) - 1));
}

}  // namespace

TEST_CASE("Ring samplings are recognised and scattered ones are not") {
    for (const auto& s : {views_37(), lights_21(), bonn_81(), no_pole()})
        CHECK(RingInterpolation::from_samples(s).has_value());
    CHECK(RingInterpolation::from_samples(views_37())->rings().size() == 6);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0, 1);
    std::vector<Direction> scattered;
    for (int i = 0; i < 40; ++i)
        scattered.push_back(
            Direction::from_spherical(Radians(1.3 * u(rng)), Radians(6.2 * u(rng))));
    CHECK_FALSE(RingInterpolation::from_samples(scattered).has_value());
    // A "ring" of two samples is not enough to interpolate along.
    CHECK_FALSE(RingInterpolation::from_samples(rings({{0, 1, 0}, {30, 2, 0}, {60, 6, 0}})));
    CHECK(DirectionInterpolator(views_37()).scheme() == InterpolationScheme::Rings);
    CHECK(DirectionInterpolator(scattered).scheme() == InterpolationScheme::Triangulation);
    CHECK(DirectionInterpolator(views_37(), InterpolationScheme::Triangulation).scheme() ==
          InterpolationScheme::Triangulation);
    CHECK_THROWS_AS(DirectionInterpolator(scattered, InterpolationScheme::Rings), InputError);
    CHECK_THROWS_AS(parse_interpolation_scheme("cubic", "--interpolation"), InputError);
    CHECK(parse_interpolation_scheme("rings", "--interpolation") == InterpolationScheme::Rings);
}

TEST_CASE("Ring interpolation is exact at the samples") {
    for (const auto& samples : {views_37(), lights_21(), bonn_81(), no_pole()}) {
        const auto r = RingInterpolation::from_samples(samples);
        REQUIRE(r);
        for (int i = 0; i < int(samples.size()); ++i) {
            const InterpolationWeights w = r->weights(samples[size_t(i)]);
            REQUIRE(w.count == 1);
            CHECK(w.index[0] == i);
            CHECK(w.weight[0] == Approx(1.0).margin(1e-12));
        }
    }
}

TEST_CASE("Ring interpolation reproduces smooth functions closely, the triangulation less") {
    for (const auto& samples : {views_37(), lights_21(), bonn_81()}) {
        const auto r = RingInterpolation::from_samples(samples);
        const SphericalTriangulation t(samples);
        std::vector<double> f;
        for (const Direction& d : samples) f.push_back(smooth(d));
        std::mt19937 rng(11);
        std::uniform_real_distribution<double> u(0, 1);
        double worst_ring = 0, worst_tri = 0;
        for (int i = 0; i < 2000; ++i) {
            const Direction d = Direction::from_spherical(
                Radians(std::acos(1 - u(rng) * (1 - std::cos(75 * M_PI / 180)))),
                Radians(2 * M_PI * u(rng)));
            const double want = smooth(d);
            worst_ring = std::max(worst_ring, std::abs(interpolate(*r, f, d) - want) / want);
            const InterpolationWeights w = t.weights(d);
            double v = 0;
            for (int k = 0; k < w.count; ++k) v += w.weight[size_t(k)] * f[size_t(w.index[k])];
            worst_tri = std::max(worst_tri, std::abs(v - want) / want);
        }
        INFO("samples " << samples.size() << ": ring " << worst_ring << ", triangulation "
                        << worst_tri);
        CHECK(worst_ring < 0.5 * worst_tri);
        CHECK(worst_ring < 0.03);
    }
}

TEST_CASE("Ring interpolation reproduces cos(theta) within 1 percent inside the cap") {
    for (const auto& samples : {lights_21(), views_37(), no_pole()}) {
        const auto r = RingInterpolation::from_samples(samples);
        std::vector<double> f;
        for (const Direction& d : samples) f.push_back(d.z());
        double worst = 0;
        for (double th = 0; th <= r->outer_theta() + 1e-12; th += 0.01)
            for (double phi = 0; phi < 2 * M_PI; phi += 0.1) {
                const Direction d = Direction::from_spherical(Radians(th), Radians(phi));
                worst = std::max(worst, std::abs(interpolate(*r, f, d) / d.z() - 1));
            }
        CHECK(worst < 0.01);
    }
}

TEST_CASE("Ring interpolation is continuous across rings, the pole and phi = 0/360") {
    for (const auto& samples : {views_37(), bonn_81(), no_pole()}) {
        const auto r = RingInterpolation::from_samples(samples);
        std::mt19937 rng(3);
        std::uniform_real_distribution<double> u(0, 1);
        std::vector<double> f(samples.size());
        for (double& v : f) v = u(rng);
        const double eps = 1e-7;
        // Across each ring boundary, in θ, at many azimuths (and beyond the outer ring).
        for (const auto& ring : r->rings())
            for (double phi = 0.05; phi < 2 * M_PI; phi += 0.3) {
                const double lo = interpolate(
                    *r, f, Direction::from_spherical(Radians(ring.theta - eps), Radians(phi)));
                const double hi = interpolate(
                    *r, f, Direction::from_spherical(Radians(ring.theta + eps), Radians(phi)));
                CHECK(std::abs(hi - lo) < 1e-4);
            }
        // Across φ = 0/360 at many θ.
        for (double th = 0.02; th < 1.5; th += 0.05) {
            const double a =
                interpolate(*r, f, Direction::from_spherical(Radians(th), Radians(2 * M_PI - eps)));
            const double b =
                interpolate(*r, f, Direction::from_spherical(Radians(th), Radians(eps)));
            CHECK(std::abs(a - b) < 1e-4);
        }
        // Towards the pole from every side: one value.
        const double at_pole = interpolate(*r, f, Direction(0, 0, 1));
        for (double phi = 0; phi < 2 * M_PI; phi += 0.4)
            CHECK(std::abs(
                      interpolate(*r, f, Direction::from_spherical(Radians(1e-7), Radians(phi))) -
                      at_pole) < 1e-4);
        // Walks in small steps: no jumps anywhere on the hemisphere.
        const double step = 1e-3;
        double worst = 0;
        for (int walk = 0; walk < 20; ++walk) {
            const double phi = 2 * M_PI * u(rng), tilt = 3 * (u(rng) - 0.5);
            double prev = interpolate(*r, f, Direction::from_spherical(Radians(0), Radians(phi)));
            for (double th = step; th < 89 * M_PI / 180; th += step) {
                const double v = interpolate(
                    *r, f, Direction::from_spherical(Radians(th), Radians(phi + tilt * th)));
                worst = std::max(worst, std::abs(v - prev));
                prev = v;
            }
        }
        CHECK(worst < 20 * step);
    }
}

TEST_CASE("Beyond the outermost ring the value is that ring's at the same azimuth") {
    const auto samples = views_37();
    const auto r = RingInterpolation::from_samples(samples);
    std::vector<double> f;
    for (const Direction& d : samples) f.push_back(smooth(d));
    for (double phi : {0.0, 10.0, 100.0, 359.0})
        CHECK(interpolate(*r, f, Direction::from_spherical(Degrees(85), Degrees(phi))) ==
              Approx(interpolate(*r, f, Direction::from_spherical(Degrees(75), Degrees(phi))))
                  .margin(1e-12));
}

TEST_CASE("Lagrange weights are exact for cubics") {
    auto q = [](double x) { return 0.3 - 1.2 * x + 0.7 * x * x - 0.4 * x * x * x; };
    const std::array<double, 4> x = {-0.4, 0.0, 0.3, 0.9};
    for (double at = -0.5; at <= 1; at += 0.125) {
        const auto w = lagrange_weights(x, 4, at);
        double v = 0;
        for (int k = 0; k < 4; ++k) v += w[size_t(k)] * q(x[size_t(k)]);
        CHECK(v == Approx(q(at)).margin(1e-12));
    }
}

TEST_CASE("The linear ring order: exact at samples, non-negative weights, continuous") {
    for (const auto& samples : {views_37(), lights_21(), bonn_81(), no_pole()}) {
        const auto r = RingInterpolation::from_samples(samples, RingInterpolation::Order::Linear);
        REQUIRE(r);
        CHECK(r->order() == RingInterpolation::Order::Linear);
        std::vector<double> f;
        for (const Direction& d : samples) f.push_back(smooth(d));
        for (size_t i = 0; i < samples.size(); ++i)
            CHECK(interpolate(*r, f, samples[i]) == Approx(f[i]).margin(1e-12));
        std::mt19937 rng(4);
        std::uniform_real_distribution<double> theta(0, 80), phi(0, 360);
        double lo = 1e300, hi = -1e300;
        for (double v : f) lo = std::min(lo, v), hi = std::max(hi, v);
        for (int i = 0; i < 400; ++i) {
            const Direction d = Direction::from_spherical(Degrees(theta(rng)), Degrees(phi(rng)));
            const InterpolationWeights w = r->weights(d);
            // The pole extrapolated from two rings (no pole sample) may weigh the second
            // ring negatively; otherwise every weight is a convex one.
            if (samples.size() != no_pole().size())
                for (int k = 0; k < w.count; ++k) CHECK(w.weight[size_t(k)] >= -1e-12);
            const double v = interpolate(*r, f, d);
            if (samples.size() != no_pole().size()) {
                CHECK(v >= lo - 1e-9);  // no overshoot: within the samples' range
                CHECK(v <= hi + 1e-9);
            }
            // Continuous: a tiny step in θ and in φ changes the value a tiny bit.
            const Direction dt =
                Direction::from_spherical(Radians(d.theta().value + 1e-7), Radians(d.phi().value));
            const Direction dp =
                Direction::from_spherical(Radians(d.theta().value), Radians(d.phi().value + 1e-7));
            CHECK(std::abs(interpolate(*r, f, dt) - v) < 1e-5);
            CHECK(std::abs(interpolate(*r, f, dp) - v) < 1e-5);
        }
        // Across φ = 0/360 on a ring.
        const Direction a = Direction::from_spherical(Degrees(37), Degrees(359.9999999)),
                        b = Direction::from_spherical(Degrees(37), Degrees(0.0000001));
        CHECK(std::abs(interpolate(*r, f, a) - interpolate(*r, f, b)) < 1e-6);
    }
    // Through the DirectionInterpolator by name.
    CHECK(parse_interpolation_scheme("rings-linear", "--interpolation") ==
          InterpolationScheme::RingsLinear);
    const DirectionInterpolator di(views_37(), InterpolationScheme::RingsLinear);
    CHECK(di.scheme() == InterpolationScheme::RingsLinear);
    REQUIRE(di.rings());
    CHECK(di.rings()->order() == RingInterpolation::Order::Linear);
    CHECK_THROWS_AS(
        DirectionInterpolator(rings({{30, 2, 0}, {60, 2, 0}}), InterpolationScheme::RingsLinear),
        InputError);
}
