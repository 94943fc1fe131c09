#include "simulator/procedural.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "simulator/random.h"

namespace btf {

namespace {
constexpr double kPi = std::numbers::pi;

double smoothstep(double e0, double e1, double x) {
    double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3 - 2 * t);
}

/// Signed periodic offset of a - b in a tile of size n: in [-n/2, n/2).
double periodic_delta(double a, double b, double n) {
    double d = std::fmod(a - b, n);
    if (d < -n / 2) d += n;
    if (d >= n / 2) d -= n;
    return d;
}

Rgb scale(const Rgb& c, double s) {
    return {float(c[0] * s), float(c[1] * s), float(c[2] * s)};
}
}  // namespace

Heightfield make_flat(const FlatParams& p) {
    Heightfield f(p.size, p.size, float(p.albedo));
    for (int j = 0; j < p.size; ++j)
        for (int i = 0; i < p.size; ++i) f.height_at(i, j) = float(p.height);
    return f;
}

Heightfield make_vgroove(const VGrooveParams& p) {
    Heightfield f(p.size, p.size, float(p.albedo));
    double slope = std::tan(p.slope_deg * kPi / 180.0);
    int half = p.period / 2;
    for (int j = 0; j < p.size; ++j)
        for (int i = 0; i < p.size; ++i) {
            int k = i % p.period;
            int from_ridge = k <= half ? k : p.period - k;
            f.height_at(i, j) = float(-from_ridge * slope);
        }
    return f;
}

Heightfield make_sinusoid(const SinusoidParams& p) {
    Heightfield f(p.size, p.size, float(p.albedo));
    for (int j = 0; j < p.size; ++j)
        for (int i = 0; i < p.size; ++i)
            f.height_at(i, j) = float(p.amplitude * std::sin(2 * kPi * i / p.period));
    return f;
}

Heightfield make_block(const BlockParams& p) {
    Heightfield f(p.size, p.size, float(p.albedo_base));
    int lo = p.size / 2 - p.width / 2, hi = lo + p.width;
    for (int j = 0; j < p.size; ++j)
        for (int i = 0; i < p.size; ++i) {
            bool top_vertex = i >= lo && i <= hi && j >= lo && j <= hi;
            f.height_at(i, j) = top_vertex ? float(p.height) : 0.0f;
            bool top_cell = i >= lo && i < hi && j >= lo && j < hi;
            if (top_cell)
                f.albedo_at(i, j) =
                    Rgb{float(p.albedo_top), float(p.albedo_top), float(p.albedo_top)};
        }
    return f;
}

namespace {

struct Coin {
    double cx, cy, radius, rotation;
    int metal;
    bool star;                                  // a star motif instead of the emblem
    std::vector<std::array<double, 3>> emblem;  // gaussian bumps: x, y (coin units), width
};

struct Metal {
    Rgb f0;
    float alpha;
};

// Normal-incidence reflectances of gold, silver and copper (approximate sRGB-linear values).
const Metal kMetals[] = {
    {{1.00f, 0.77f, 0.34f}, 0.22f},
    {{0.95f, 0.93f, 0.88f}, 0.18f},
    {{0.95f, 0.64f, 0.54f}, 0.26f},
};

/// Height above the coin's base of a point at coin-local (u, v), in coin radii (|(u,v)| <= 1),
/// for a coin of radius R texels; the relief is in texels.
double coin_relief(const Coin& c, double u, double v) {
    double r = std::hypot(u, v);
    double rim = smoothstep(0.84, 0.88, r);  // raised rim
    double bead_ring = 0;                    // a ring of beads inside the rim
    {
        double a = std::atan2(v, u);
        int n = 40;
        double sector = std::round(a / (2 * kPi / n)) * (2 * kPi / n);
        double bx = 0.78 * std::cos(sector), by = 0.78 * std::sin(sector);
        double d = std::hypot(u - bx, v - by);
        bead_ring = 1 - smoothstep(0.025, 0.04, d);
    }
    double emblem = 0;
    for (const auto& b : c.emblem) {
        double d2 = (u - b[0]) * (u - b[0]) + (v - b[1]) * (v - b[1]);
        emblem += std::exp(-d2 / (2 * b[2] * b[2]));
    }
    double motif = smoothstep(0.5, 0.6, emblem) * (1 - smoothstep(0.6, 0.65, r));
    if (c.star) {
        // A five-pointed star: its boundary radius runs linearly between the inner and outer
        // vertices, a triangle wave in the polar angle.
        double sector = 2 * kPi / 5, phase = std::fmod(std::atan2(v, u) + 2 * kPi, sector) / sector;
        double boundary = 0.22 + (0.5 - 0.22) * std::abs(1 - 2 * phase);
        motif = 1 - smoothstep(boundary - 0.03, boundary, r);
    }
    // Short radial bars between the emblem and the beads read as lettering.
    double a = std::atan2(v, u);
    double letters = (std::sin(a * 30) > 0.35 ? 1.0 : 0.0) * smoothstep(0.64, 0.66, r) *
                     (1 - smoothstep(0.70, 0.72, r)) * (std::sin(a * 3 + 1) > -0.6 ? 1.0 : 0.0);
    double scale = c.radius / 20.0;  // relief grows with the coin
    return scale * (1.0 * rim + 0.45 * bead_ring + 0.7 * motif + 0.4 * letters);
}

}  // namespace

Heightfield make_coins(const CoinsParams& p) {
    const int n = p.size;
    Heightfield f(n, n, 0.1f);
    Rng rng(hash_combine(p.seed, 0xc011));

    // Dark woven cloth: threads along x and y passing over and under each other.
    const int weave = 4;
    const double cloth_amp = 0.15 * n / 256.0 + 0.05;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            double wx = std::cos(2 * kPi * i / weave), wy = std::cos(2 * kPi * j / weave);
            bool over = ((i / weave + j / weave) % 2) == 0;
            f.height_at(i, j) = float(cloth_amp * (over ? wx : wy));
            Rng texel(hash_combine(p.seed, uint64_t(j) * uint64_t(n) + uint64_t(i)));
            double shade = 0.75 + 0.5 * texel.uniform_double();
            f.albedo_at(i, j) = scale(Rgb{0.05f, 0.07f, 0.12f}, shade);
        }

    // Place coins without overlap on the torus.
    std::vector<Coin> coins;
    const double radii[] = {0.07 * n, 0.09 * n, 0.11 * n};
    for (int attempt = 0; attempt < 4000 && int(coins.size()) < p.count; ++attempt) {
        Coin c;
        c.radius = radii[rng.next_u32() % 3];
        c.cx = rng.uniform(0, n);
        c.cy = rng.uniform(0, n);
        bool fits = 2 * c.radius + 2 < n;
        for (const Coin& o : coins) {
            double d = std::hypot(periodic_delta(c.cx, o.cx, n), periodic_delta(c.cy, o.cy, n));
            if (d < c.radius + o.radius + 0.01 * n) fits = false;
        }
        if (!fits) continue;
        c.rotation = rng.uniform(0, 2 * kPi);
        c.metal = int(rng.next_u32() % 3);
        c.star = rng.next_u32() % 3 == 0;
        int bumps = 3 + int(rng.next_u32() % 3);
        for (int b = 0; b < bumps; ++b)
            c.emblem.push_back(
                {rng.uniform(-0.3, 0.3), rng.uniform(-0.35, 0.35), rng.uniform(0.09, 0.16)});
        coins.push_back(std::move(c));
    }

    std::vector<uint8_t> lobe_ids;
    for (const Metal& m : kMetals)
        lobe_ids.push_back(f.add_lobe({m.f0, float(std::min(1.0, m.alpha * p.roughness))}));

    const double thickness = 0.012 * n + 0.5;
    for (const Coin& c : coins) {
        int r0 = int(std::ceil(c.radius)) + 1;
        int ci = int(std::floor(c.cx)), cj = int(std::floor(c.cy));
        double cs = std::cos(c.rotation), sn = std::sin(c.rotation);
        auto local = [&](double x, double y, double& u, double& v) {
            double dx = periodic_delta(x, c.cx, n) / c.radius,
                   dy = periodic_delta(y, c.cy, n) / c.radius;
            u = cs * dx + sn * dy;
            v = -sn * dx + cs * dy;
        };
        for (int j = cj - r0; j <= cj + r0; ++j)
            for (int i = ci - r0; i <= ci + r0; ++i) {
                double u, v;
                local(i, j, u, v);
                double r = std::hypot(u, v);
                // Vertex heights: the coin's side is a one-texel bevel down to the cloth.
                double edge = std::clamp((1 - r) * c.radius, 0.0, 1.0);
                if (edge > 0) {
                    double top = thickness + coin_relief(c, u, v);
                    float& h = f.height_at(i, j);
                    h = float(std::max<double>(h, edge * top + (1 - edge) * h));
                }
                local(i + 0.5, j + 0.5, u, v);
                if (std::hypot(u, v) < 1 - 0.5 / c.radius) {
                    const Metal& m = kMetals[c.metal];
                    Rng texel(hash_combine(p.seed ^ 0x5eed, f.index(i, j)));
                    double tarnish = 0.85 + 0.15 * texel.uniform_double();
                    f.albedo_at(i, j) = scale(m.f0, 0.3 * tarnish);
                    f.lobe_at(i, j) = lobe_ids[c.metal];
                }
            }
    }
    return f;
}

Heightfield make_corn(const CornParams& p) {
    const int n = p.size;
    Heightfield f(n, n, 0.1f);
    const double w = double(n) / p.rows, len = double(n) / p.kernels;
    const double dome = 0.35 * std::min(w, len);
    const uint8_t gloss = f.add_lobe({{0.04f, 0.04f, 0.04f}, 0.12f});
    std::vector<double> row_offset(p.rows);
    Rng rng(hash_combine(p.seed, 0xc024));
    // Neighbouring rows are staggered by about half a kernel, as on a cob.
    for (int r = 0; r < p.rows; ++r)
        row_offset[size_t(r)] = (r % 2) * 0.5 * len + rng.uniform(-0.15, 0.15) * len;

    // Which kernel covers (x, y), and where in it (u, v in [-1, 1]).
    auto kernel_at = [&](double x, double y, int& row, int& k, double& u, double& v) {
        double xw = std::fmod(std::fmod(x, n) + n, n);
        row = std::min(int(xw / w), p.rows - 1);
        double yw = std::fmod(std::fmod(y - row_offset[row], n) + n, n);
        k = std::min(int(yw / len), p.kernels - 1);
        u = (xw - (row + 0.5) * w) / (0.47 * w);
        v = (yw - (k + 0.5) * len) / (0.47 * len);
    };
    // Kernels are squarish, packed tight, with flattened rounded crowns.
    auto shape = [](double u, double v) {
        double r = std::pow(std::pow(std::abs(u), 3.5) + std::pow(std::abs(v), 3.5), 1 / 3.5);
        return r < 1 ? std::pow(1 - std::pow(r, 3), 0.5) : 0.0;
    };

    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            int row, k;
            double u, v;
            kernel_at(i, j, row, k, u, v);
            f.height_at(i, j) = float(dome * shape(u, v));

            kernel_at(i + 0.5, j + 0.5, row, k, u, v);
            double s = shape(u, v);
            if (s <= 0) {
                f.albedo_at(i, j) = Rgb{0.12f, 0.08f, 0.03f};
                continue;
            }
            Rng kernel(hash_combine(p.seed, uint64_t(row) * 4096 + uint64_t(k)));
            double pick = kernel.uniform_double(), bright = 0.8 + 0.3 * kernel.uniform_double();
            Rgb base = pick < 0.06   ? Rgb{0.55f, 0.18f, 0.06f}  // a few reddish kernels
                       : pick < 0.12 ? Rgb{0.85f, 0.78f, 0.45f}  // and a few pale ones
                                     : Rgb{0.85f, 0.55f, 0.08f};
            // Kernels are darker towards their edges, where the pericarp thins to the cob.
            f.albedo_at(i, j) = scale(base, bright * (0.55 + 0.45 * std::sqrt(s)));
            f.lobe_at(i, j) = gloss;
        }
    return f;
}

}  // namespace btf
