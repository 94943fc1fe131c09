// Renderer tests against exact answers (flat plane, V-groove masking/shadowing, sinusoid
// shadowing, parallax), reciprocity, and thread-count independence.
#include "simulator/renderer.h"

#include <tbb/task_arena.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/error.h"

using namespace btf;

namespace {
constexpr double kPi = std::numbers::pi;

Direction dir(double theta_deg, double phi_deg) {
    return Direction::from_spherical(Degrees(theta_deg), Degrees(phi_deg));
}

double mean(const Image& img, int channel = 0) {
    double s = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) s += img.at(x, y, channel);
    return s / double(img.pixel_count());
}

RenderOptions options(int size, int spp) {
    RenderOptions o;
    o.size = size;
    o.spp = spp;
    return o;
}

// ---- V-groove: closed form -------------------------------------------------------------
//
// Grooves run along y with facets of slope a: facet A (normal nA = (sin a, 0, cos a)) and
// facet B (nB = (-sin a, 0, cos a)), each of width w = (P/2)/cos a across one period P.
// The rectified image is the parallel projection along v onto the base plane, under which a
// surface element dS with normal n covers dS (n.v)/v_z of base plane. So the image mean is
//   L = (1/P) sum_f  w (n_f.v)/v_z  rho/pi E (n_f.l)  g_f,
// where g_f is the fraction of facet f both visible and lit. In a V-cavity the opposite
// ridge hides the lower part of a facet from a direction on its side: a ray grazing the
// ridge with projected slope k = v_z/|v_x| meets the facing facet (slope t = tan a) at depth
// P t k/(k + t) out of P t / 2, so the visible fraction is 2k/(k+t) = 2 (N.n)(N.v)/(n.v)
// (Torrance-Sparrow's masking term, N = z); from the far side a front-facing facet is fully
// visible. Shadowing is the same with l. Both hide the facet's lower part, so the part both
// visible and lit is g_f = min(1, G_f(v), G_f(l)), and 0 when n_f.v <= 0 or n_f.l <= 0:
//   L = rho E / (2 pi cos a) sum_f (n_f.v)(n_f.l)/v_z min(1, G_f(v), G_f(l)).
// A flat plane (a = 0) gives rho/pi E l_z, as it must.
double vgroove_mean_closed_form(double slope_deg, double rho, double E, const Direction& v,
                                const Direction& l) {
    double a = slope_deg * kPi / 180;
    double total = 0;
    for (double side : {1.0, -1.0}) {
        double nx = side * std::sin(a), nz = std::cos(a);
        double nv = nx * v.x() + nz * v.z(), nl = nx * l.x() + nz * l.z();
        if (nv <= 0 || nl <= 0) continue;
        double gv = 2 * nz * v.z() / nv, gl = 2 * nz * l.z() / nl;
        total += nv * nl / v.z() * std::min({1.0, gv, gl});
    }
    return rho * E / (2 * kPi * std::cos(a)) * total;
}

// The V-groove's cross-section (x, z) with exact ray/segment intersection, for brute-force
// checks that share nothing with the renderer: ridges at x = k P (z = 0), valleys at
// x = (k + 1/2) P (z = -P/2 tan a).
struct VProfile2D {
    double P, t;  // period, facet slope tan a
    VProfile2D(double period, double slope_deg) : P(period), t(std::tan(slope_deg * kPi / 180)) {}

    double height(double x) const {
        double k = x - P * std::floor(x / P);
        return -t * std::min(k, P - k);
    }
    /// Unit normal (nx, nz) of the facet under x.
    std::array<double, 2> normal(double x) const {
        double k = x - P * std::floor(x / P), c = 1 / std::sqrt(1 + t * t);
        return {(k < P / 2 ? t : -t) * c, c};
    }
    /// First hit t > 1e-9 of (x0, z0) + s (dx, dz) with the profile; false if none.
    bool hit(double x0, double z0, double dx, double dz, double& xh, double& zh) const {
        double best = INFINITY;
        long k0 = long(std::floor(x0 / P));
        for (long k = k0 - 64; k <= k0 + 64; ++k)
            for (int half = 0; half < 2; ++half) {
                double xa = (k + 0.5 * half) * P, xb = xa + 0.5 * P;
                double za = half ? -t * P / 2 : 0, zb = half ? 0 : -t * P / 2;
                // Solve (x0, z0) + s (dx, dz) = A + u (B - A).
                double ex = xb - xa, ez = zb - za;
                double det = dx * (-ez) - dz * (-ex);
                if (std::abs(det) < 1e-15) continue;
                double rx = xa - x0, rz = za - z0;
                double s = (rx * (-ez) - rz * (-ex)) / det;
                double u = (dx * rz - dz * rx) / det;
                if (s > 1e-9 && u >= 0 && u <= 1 && s < best) best = s;
            }
        if (!std::isfinite(best)) return false;
        xh = x0 + best * dx;
        zh = z0 + best * dz;
        return true;
    }
    /// Direct radiance at surface point x (lit Lambertian, 2D shadow test along l).
    double direct(double x, double rho, double E, const Direction& l) const {
        auto n = normal(x);
        double nl = n[0] * l.x() + n[1] * l.z();
        if (nl <= 0) return 0;
        double xh = 0, zh = 0, z = height(x);
        if (hit(x + 1e-9 * n[0], z + 1e-9 * n[1], l.x(), l.z(), xh, zh)) return 0;
        return rho / kPi * E * nl;
    }
    /// The surface point the rectified texel at base-plane xb shows, along view v.
    double seen_from(double xb, const Direction& v) const {
        double xh = 0, zh = 0;
        double x0 = xb + v.x() / v.z() * 0.001, z0 = 0.001;  // just above the ridges
        bool ok = hit(x0, z0, -v.x(), -v.z(), xh, zh);
        REQUIRE(ok);
        return xh;
    }
};

// The same mean by brute force in 2D: the point each texel sees, lit or shadowed.
double vgroove_mean_brute_force(double slope_deg, double rho, double E, const Direction& v,
                                const Direction& l) {
    VProfile2D g(2.0, slope_deg);
    const int n = 20000;
    double sum = 0;
    for (int i = 0; i < n; ++i) sum += g.direct(g.seen_from((i + 0.5) / n * g.P, v), rho, E, l);
    return sum / n;
}

// One bounce on top: for a groove invariant along y, the cosine-weighted hemisphere
// integral of Lambertian radiance over an infinite strip reduces to the cross-section,
// integral cos(theta) dw = pi/2 integral cos(phi) dphi, so the reflected indirect radiance is
//   L1(p) = rho/pi * pi/2 * integral_{-pi/2}^{pi/2} L0(q(phi)) cos(phi) dphi,
// q(phi) the point seen from p at angle phi from its normal in the cross-section.
double vgroove_mean_one_bounce(double slope_deg, double rho, double E, const Direction& v,
                               const Direction& l) {
    VProfile2D g(2.0, slope_deg);
    const int n = 400, m = 400;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        double x = g.seen_from((i + 0.5) / n * g.P, v);
        auto nrm = g.normal(x);
        double z = g.height(x), indirect = 0;
        for (int j = 0; j < m; ++j) {
            double phi = -kPi / 2 + (j + 0.5) / m * kPi;
            // Rotate the normal by phi in the cross-section.
            double dx = nrm[0] * std::cos(phi) + nrm[1] * std::sin(phi);
            double dz = -nrm[0] * std::sin(phi) + nrm[1] * std::cos(phi);
            double xh = 0, zh = 0;
            if (g.hit(x + 1e-9 * nrm[0], z + 1e-9 * nrm[1], dx, dz, xh, zh))
                indirect += g.direct(xh, rho, E, l) * std::cos(phi) * (kPi / m);
        }
        sum += g.direct(x, rho, E, l) + rho / 2 * indirect;
    }
    return sum / n;
}
}  // namespace

TEST_CASE("Renderer: a flat Lambertian plane renders exactly rho/pi * E * cos(theta_l)") {
    Surface s = make_surface("flat:size=32,albedo=0.6");
    RenderOptions o = options(32, 4);
    o.irradiance = 2.0;
    Renderer r(s, o);
    for (auto [tv, pv, tl, pl] : std::vector<std::array<double, 4>>{
             {0, 0, 0, 0}, {30, 40, 60, 200}, {75, 300, 45, 10}, {60, 90, 85, 270}}) {
        Image img = r.render(dir(tv, pv), dir(tl, pl), 1);
        double expected = 0.6 / kPi * 2.0 * std::cos(tl * kPi / 180);
        for (float v : img.values()) REQUIRE(v == Approx(expected).epsilon(1e-5));
    }
}

TEST_CASE("Renderer: grazing rays wrap through many tiles of a small periodic surface") {
    // A 4-texel tile seen at 80 degrees: each primary and shadow ray crosses several tiles.
    Surface s = make_surface("vgroove:size=4,period=4,slope_deg=30,albedo=0.7");
    Renderer r(s, options(64, 4));
    Direction v = dir(80, 10), l = dir(70, 200);
    double expected = vgroove_mean_closed_form(30, 0.7, 1.0, v, l);
    RenderStats stats;
    CHECK(mean(r.render(v, l, 3, &stats)) == Approx(expected).epsilon(0.01));
    CHECK(stats.missed == 0);  // no primary ray leaks through the periodic surface
    CHECK(stats.primary == 64u * 64u * 4u);
    Surface flat = make_surface("flat:size=4,albedo=0.5,height=3");
    Image img = Renderer(flat, options(16, 1)).render(dir(85, 33), dir(80, 123), 1);
    for (float x : img.values())
        REQUIRE(x == Approx(0.5 / kPi * std::cos(80 * kPi / 180)).epsilon(1e-5));
}

TEST_CASE("V-groove closed form agrees with a brute-force 2D trace") {
    for (auto [a, tv, pv, tl, pl] : std::vector<std::array<double, 5>>{{45, 0, 0, 0, 0},
                                                                       {45, 60, 0, 30, 0},
                                                                       {45, 60, 180, 50, 180},
                                                                       {30, 70, 0, 70, 180},
                                                                       {50, 20, 0, 75, 180},
                                                                       {40, 65, 180, 10, 0}}) {
        Direction v = dir(tv, pv), l = dir(tl, pl);
        INFO("slope " << a << " view " << v.to_string() << " light " << l.to_string());
        CHECK(vgroove_mean_closed_form(a, 0.8, 1, v, l) ==
              Approx(vgroove_mean_brute_force(a, 0.8, 1, v, l)).epsilon(2e-3).margin(1e-5));
    }
}

TEST_CASE("Renderer: V-groove mean radiance matches Torrance-Sparrow V-cavity masking/shadowing") {
    Surface s = make_surface("vgroove:size=64,period=16,slope_deg=45,albedo=0.8");
    Renderer r(s, options(64, 16));
    // In-plane and out-of-plane directions, masked and shadowed, front and back lit.
    for (auto [tv, pv, tl, pl] : std::vector<std::array<double, 4>>{{0, 0, 0, 0},
                                                                    {60, 0, 30, 0},
                                                                    {60, 180, 50, 180},
                                                                    {70, 0, 70, 180},
                                                                    {20, 0, 75, 180},
                                                                    {65, 180, 10, 0},
                                                                    {55, 30, 60, 160},
                                                                    {40, 90, 60, 270}}) {
        Direction v = dir(tv, pv), l = dir(tl, pl);
        INFO("view " << v.to_string() << " light " << l.to_string());
        double expected = vgroove_mean_closed_form(45, 0.8, 1, v, l);
        CHECK(mean(r.render(v, l, 11)) == Approx(expected).epsilon(0.004).margin(1e-4));
    }
}

TEST_CASE("Renderer: one-bounce interreflection in a V-groove matches the 2D strip integral") {
    Surface s = make_surface("vgroove:size=32,period=16,slope_deg=50,albedo=0.7");
    RenderOptions o = options(32, 256);
    o.interreflection = true;
    Renderer r(s, o);
    for (auto [tv, pv, tl, pl] :
         std::vector<std::array<double, 4>>{{0, 0, 0, 0}, {40, 0, 60, 180}, {30, 60, 35, 0}}) {
        Direction v = dir(tv, pv), l = dir(tl, pl);
        INFO("view " << v.to_string() << " light " << l.to_string());
        double direct = vgroove_mean_closed_form(50, 0.7, 1, v, l);
        double expected = vgroove_mean_one_bounce(50, 0.7, 1, v, l);
        REQUIRE(expected > 1.1 * direct);  // the bounce matters here
        CHECK(mean(r.render(v, l, 2)) == Approx(expected).epsilon(0.01));
    }
}

TEST_CASE("Renderer: sinusoid shadowed fraction matches the analytic tangent-ray construction") {
    const double A = 20, P = 256;
    Surface s = make_surface("sinusoid:size=256,period=256,amplitude=20");
    RenderOptions o = options(512, 1);
    Renderer r(s, o);
    for (double theta_l : {70.0, 75.0, 80.0}) {
        // Light towards +x with ray slope k; the self-shadowed band h' > k ends at b near the
        // crest; the ray from b back towards -x lands at x_s: [x_s, b] is dark.
        double k = 1 / std::tan(theta_l * kPi / 180);
        double w = 2 * kPi / P;
        double c = k / (A * w);
        REQUIRE(c < 1);
        double b = std::acos(c) / w;
        auto h = [&](double x) { return A * std::sin(w * x); };
        auto g = [&](double x) { return h(b) - k * (b - x) - h(x); };
        double hi = -b, lo = hi;
        while (g(lo) > 0) lo -= 0.01;
        for (int i = 0; i < 60; ++i) {
            double mid = 0.5 * (lo + hi);
            (g(mid) > 0 ? hi : lo) = mid;
        }
        double expected = (b - lo) / P;
        Image img = r.render(dir(0, 0), dir(theta_l, 0), 5);
        size_t dark = 0;
        for (int y = 0; y < img.height(); ++y)
            for (int x = 0; x < img.width(); ++x) dark += img.at(x, y, 0) == 0.0f;
        double fraction = double(dark) / double(img.pixel_count());
        INFO("theta_l " << theta_l);
        CHECK(fraction == Approx(expected).margin(2.0 / 512));
    }
}

TEST_CASE("Renderer: a raised block shifts by h * tan(theta_v) in the rectified image") {
    Surface s = make_surface("block:size=64,width=16,height=8,albedo_top=1,albedo_base=0");
    Renderer r(s, options(64, 16));
    auto centroid = [](const Image& img, bool along_x) {
        double sum = 0, weighted = 0;
        for (int y = 0; y < img.height(); ++y)
            for (int x = 0; x < img.width(); ++x) {
                double v = img.at(x, y, 0);
                // Texture coordinates of the texel centre (image row 0 is texture top).
                double coord = along_x ? x + 0.5 : img.height() - y - 0.5;
                sum += v;
                weighted += v * coord;
            }
        return weighted / sum;
    };
    for (double theta : {0.0, 30.0, 45.0, 60.0}) {
        double shift = 8 * std::tan(theta * kPi / 180);
        INFO("theta_v " << theta);
        CHECK(centroid(r.render(dir(theta, 0), dir(0, 0), 2), true) ==
              Approx(32 - shift).margin(0.03));
        CHECK(centroid(r.render(dir(theta, 90), dir(0, 0), 2), false) ==
              Approx(32 - shift).margin(0.03));
        CHECK(centroid(r.render(dir(theta, 180), dir(0, 0), 2), true) ==
              Approx(32 + shift).margin(0.03));
    }
}

TEST_CASE("Renderer: reciprocity of the tile-mean reflectance on coins") {
    // The tile mean of a rectified capture is (1/A) integral f(l, v) E (n.l) (n.v) / v_z
    // visible-and-lit dA; with a reciprocal BRDF (Lambert, GGX with Smith and Schlick) the
    // integrand times v_z is symmetric in v and l, so L(v, l) v_z = L(l, v) l_z.
    Surface s = make_surface("coins:size=96,seed=3,count=6");
    Renderer r(s, options(96, 16));
    for (auto [tv, pv, tl, pl] : std::vector<std::array<double, 4>>{
             {30, 0, 60, 150}, {50, 45, 20, 300}, {70, 200, 40, 10}}) {
        Direction v = dir(tv, pv), l = dir(tl, pl);
        INFO("view " << v.to_string() << " light " << l.to_string());
        double forward = mean(r.render(v, l, 1), 1) * v.z();
        double backward = mean(r.render(l, v, 1), 1) * l.z();
        CHECK(forward == Approx(backward).epsilon(0.02));
    }
}

TEST_CASE("Renderer: mirror symmetry of the V-groove") {
    Surface s = make_surface("vgroove:size=32,period=8,slope_deg=40");
    Renderer r(s, options(32, 4));
    // Mirroring y (phi -> -phi) leaves the grooves unchanged and mirrors the image rows
    // about the tile; the mean radiance is exactly the same.
    double a = mean(r.render(dir(50, 30), dir(40, 110), 1));
    double b = mean(r.render(dir(50, 330), dir(40, 250), 1));
    CHECK(a == Approx(b).epsilon(1e-3));
}

TEST_CASE("Renderer: same image for 1 and 2 threads, and for packets and single rays") {
    Surface s = make_surface("corn:size=64,seed=2");
    RenderOptions o = options(64, 4);
    o.interreflection = true;
    o.light_radius_deg = 5;
    Renderer r(s, o);
    Direction v = dir(40, 30), l = dir(50, 200);
    Image one, two;
    tbb::task_arena(1).execute([&] { one = r.render(v, l, 42); });
    tbb::task_arena(2).execute([&] { two = r.render(v, l, 42); });
    REQUIRE(one.values() == two.values());
    REQUIRE(one.values() != r.render(v, l, 43).values());

    o.packets = false;
    Image single = Renderer(s, o).render(v, l, 42);
    double max_diff = 0;
    for (size_t i = 0; i < one.size(); ++i)
        max_diff = std::max(max_diff, double(std::abs(one.values()[i] - single.values()[i])));
    CHECK(max_diff < 1e-4);
}

TEST_CASE("Renderer: an area light keeps a flat plane exact and softens shadow edges") {
    RenderOptions o = options(32, 16);
    o.light_radius_deg = 8;
    Image flat =
        Renderer(make_surface("flat:size=32,albedo=0.5"), o).render(dir(0, 0), dir(40, 0), 9);
    CHECK(mean(flat) == Approx(0.5 / kPi * std::cos(40 * kPi / 180)).epsilon(2e-3));

    // The block's shadow on the base, across the penumbra: the fraction of the lamp's
    // cos-weighted cone not blocked by the block's top edge (x = 24, height 8), integrated on
    // a fine grid over the cone and the texel, against the rendered row through the block.
    Surface block = make_surface("block:size=64,width=16,height=8,albedo_top=0.5,albedo_base=0.5");
    RenderOptions b = options(64, 256);  // 2048 samples per column: noise ~0.01
    b.light_radius_deg = 8;
    Image img = Renderer(block, b).render(dir(0, 0), dir(45, 0), 1);
    const double lit = 0.5 / kPi * std::cos(45 * kPi / 180), alpha = 8 * kPi / 180;
    Direction axis = dir(45, 0);
    // Basis around the lamp axis (in the x-z plane, so t = y).
    double ax = axis.x(), az = axis.z();
    auto lit_fraction = [&](double x) {
        double open = 0, all = 0;
        for (int i = 0; i < 200; ++i)
            for (int j = 0; j < 200; ++j) {
                double th = (i + 0.5) / 200 * alpha, ph = (j + 0.5) / 200 * 2 * kPi;
                double weight = std::sin(th);
                // axis * cos + u * sin cos + y * sin sin, u = (az, 0, -ax) is perpendicular.
                double wx = ax * std::cos(th) + az * std::sin(th) * std::cos(ph);
                double wz = az * std::cos(th) - ax * std::sin(th) * std::cos(ph);
                all += weight * wz;
                if (wz / wx >= 8 / (24 - x)) open += weight * wz;
            }
        return open / all;
    };
    // Rows through the block's middle (texture y 28..35); the penumbra is around x = 16.
    for (int x = 12; x < 21; ++x) {
        double expected = 0, rendered = 0;
        for (int k = 0; k < 8; ++k) expected += lit_fraction(x + (k + 0.5) / 8) / 8;
        for (int y = 28; y < 36; ++y) rendered += img.at(x, img.height() - 1 - y, 0) / lit / 8;
        INFO("x " << x);
        CHECK(rendered == Approx(expected).margin(0.03));
    }
}

TEST_CASE("Renderer: directions below the horizon and bad options are input errors") {
    Surface s = make_surface("flat:size=8");
    Renderer r(s, options(8, 1));
    Direction below(0.3, 0.1, -0.5);
    CHECK_THROWS_AS(r.render(below, dir(0, 0), 1), InputError);
    CHECK_THROWS_WITH(r.render(dir(0, 0), below, 1),
                      Catch::Contains("light") && Catch::Contains("below the horizon"));
    CHECK_THROWS_WITH(r.render(dir(90, 0), dir(0, 0), 1), Catch::Contains("horizon"));
    CHECK_THROWS_WITH(Renderer(s, options(0, 1)), Catch::Contains("size"));
    CHECK_THROWS_WITH(Renderer(s, options(8, 0)), Catch::Contains("spp"));
}
