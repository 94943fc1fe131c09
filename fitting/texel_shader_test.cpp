// TexelShader: the octahedral direction map, texel footprints (wrap, orientation), agreement
// with the model's reconstruction at sampled directions and with the naive evaluation
// between them, the per-frame light contraction, a truncated pixel mode, and the horizon.
#include "fitting/texel_shader.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

using namespace btf;
using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

/// Rings of directions: (theta in degrees, count) each, azimuths evenly spaced from 0.
std::vector<Direction> rings(std::initializer_list<std::pair<double, int>> list) {
    std::vector<Direction> out;
    for (const auto& [theta, count] : list)
        for (int i = 0; i < count; ++i)
            out.push_back(Direction::from_spherical(Degrees(theta), Degrees(360.0 * i / count)));
    return out;
}

// 15 views × 6 lights over an 8 × 6 RGB texture whose texels all differ.
TensorTexture small_model(int pixel_rank) {
    const std::vector<Direction> views = rings({{0, 1}, {30, 6}, {60, 8}});
    const std::vector<Direction> lights = rings({{0, 1}, {45, 5}});
    const int V = int(views.size()), L = int(lights.size());
    DataTensor D(V, L, 8, 6, 3, 64);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            for (size_t p = 0; p < D.pixels(); ++p) {
                const double texel = double((p * 37) % 48) / 48;  // scrambled per texel
                D.at(v, l, p) = float((0.2 + texel) * (0.3 + views[v].z() + 0.3 * views[v].x()) *
                                          (0.5 + lights[l].z() + 0.2 * lights[l].y() * (p % 3)) +
                                      0.1 * texel * views[v].y() * lights[l].x());
            }
    TuckerOptions o;
    o.ranks = TuckerRanks{V, L, pixel_rank};
    return fit_tensor_texture(D, views, lights, o);
}

Vector3f vec(const Direction& d) {
    return Vector3f(float(d.x()), float(d.y()), float(d.z()));
}

// The texture coordinates of the centre of texel (x, y) (row 0 at the top).
Vector2f texel_centre(int x, int y, int w, int h) {
    return {(float(x) + 0.5f) / float(w), 1 - (float(y) + 0.5f) / float(h)};
}

}  // namespace

TEST_CASE("Octahedral hemisphere map: round trip, the normal at the centre, horizon at the rim") {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int i = 0; i < 200; ++i) {
        const Vector2f q(u(rng), u(rng));
        const Vector3f d = square_to_hemisphere(q);
        CHECK(d.norm() == Approx(1).epsilon(1e-6));
        CHECK(d.z() >= 0);
        CHECK((hemisphere_to_square(d) - q).norm() < 1e-5);
    }
    CHECK((square_to_hemisphere({0, 0}) - Vector3f(0, 0, 1)).norm() < 1e-7);
    CHECK(square_to_hemisphere({1, 1}).x() == Approx(1));  // (px, py) = (1, 0)
    CHECK(square_to_hemisphere({0, 0}).z() == Approx(1));
    CHECK(square_to_hemisphere({1, -1}).y() == Approx(1));   // (px, py) = (0, 1)
    CHECK(square_to_hemisphere({-1, 1}).y() == Approx(-1));  // (px, py) = (0, -1)
}

TEST_CASE("texel_footprint: centres, wrap at the edges, v up the texture, whole tiles") {
    const int w = 8, h = 6;
    const Vector2f c = texel_centre(3, 1, w, h);
    TexelFootprint f = texel_footprint(c.x(), c.y(), w, h);
    CHECK(f.texel[0] == 1 * w + 3);
    CHECK(f.weight[0] == Approx(1).margin(1e-5));
    // Another tile, same texel.
    f = texel_footprint(c.x() + 3, c.y() - 2, w, h);
    CHECK(f.texel[0] == 1 * w + 3);
    CHECK(f.weight[0] == Approx(1).margin(1e-5));
    // u = 0 lies halfway between the last column and the first; a quarter texel below v = 1
    // the top row blends with the bottom one (v wraps; row 0 is the top).
    f = texel_footprint(0.0f, 1 - 0.25f / float(h), w, h);
    CHECK(f.texel[0] == 5 * w + 7);
    CHECK(f.texel[1] == 5 * w + 0);
    CHECK(f.texel[2] == 0 * w + 7);
    CHECK(f.texel[3] == 0 * w + 0);
    CHECK(f.weight[0] == Approx(0.125f));
    CHECK(f.weight[1] == Approx(0.125f));
    CHECK(f.weight[2] == Approx(0.375f));
    CHECK(f.weight[3] == Approx(0.375f));
}

TEST_CASE("TexelShader reproduces the model at sampled directions and texel centres") {
    for (int rp : {0, 20}) {
        INFO("pixel rank " << rp);
        const TensorTexture m = small_model(rp);
        const TexelShader shader(m);
        TexelShader::Scratch s;
        std::vector<float> want(m.pixels());
        float got[3];
        for (int v : {0, 2, 9, 14})
            for (int l : {0, 3}) {
                m.tucker.reconstruct(v, l, want.data());
                for (int y = 0; y < m.height; ++y)
                    for (int x = 0; x < m.width; ++x) {
                        const Vector2f uv = texel_centre(x, y, m.width, m.height);
                        shader.shade(uv.x(), uv.y(), vec(m.views[size_t(v)]),
                                     vec(m.lights[size_t(l)]), got, s);
                        for (int c = 0; c < 3; ++c) {
                            const float expected = want[size_t(y * m.width + x) * 3 + size_t(c)];
                            // The direction tables interpolate bilinearly between nodes ~1.4°
                            // apart across the kinks of the piecewise-cubic ring interpolation
                            // at the samples (72° apart on the light ring): about a percent.
                            REQUIRE(got[c] == Approx(expected).epsilon(0.02).margin(1e-3));
                        }
                        shader.shade_reference(uv.x(), uv.y(), vec(m.views[size_t(v)]),
                                               vec(m.lights[size_t(l)]), got);
                        for (int c = 0; c < 3; ++c)
                            REQUIRE(
                                got[c] ==
                                Approx(want[size_t(y * m.width + x) * 3 + size_t(c)]).margin(1e-4));
                    }
            }
    }
}

TEST_CASE("TexelShader: fast = naive between samples, and the light contraction = the full one") {
    const TensorTexture m = small_model(0);
    const TexelShader shader(m);
    TexelShader::Scratch s;
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> U(0, 1);
    auto random_dir = [&] {
        const float z = 0.05f + 0.95f * U(rng), phi = 6.2831853f * U(rng);
        const float r = std::sqrt(1 - z * z);
        return Vector3f(r * std::cos(phi), r * std::sin(phi), z);
    };
    double worst = 0, peak = 0;
    for (int i = 0; i < 300; ++i) {
        const float u = 5 * U(rng) - 2, v = 5 * U(rng) - 2;
        const Vector3f view = random_dir(), light = random_dir();
        float fast[3], naive[3], contracted[3];
        shader.shade(u, v, view, light, fast, s);
        shader.shade_reference(u, v, view, light, naive);
        const TexelShader::LightContraction lc = shader.contract_light(light);
        shader.shade(lc, u, v, view, contracted, s);
        for (int c = 0; c < 3; ++c) {
            worst = std::max(worst, double(std::abs(fast[c] - naive[c])));
            peak = std::max(peak, double(std::abs(naive[c])));
            REQUIRE(contracted[c] == Approx(fast[c]).margin(1e-5));
        }
    }
    INFO("worst table error " << worst << " of peak " << peak);
    CHECK(peak > 0.5);
    CHECK(worst < 0.01 * peak);
}

TEST_CASE("TexelShader: directions at or below the horizon give black") {
    const TensorTexture m = small_model(0);
    const TexelShader shader(m);
    TexelShader::Scratch s;
    float out[3] = {1, 1, 1};
    const Vector3f up(0, 0, 1), below = Vector3f(0.3f, 0, -0.2f).normalized(), grazing(1, 0, 0);
    for (const auto& [view, light] : {std::pair{up, below}, std::pair{below, up},
                                      std::pair{grazing, up}, std::pair{up, grazing}}) {
        shader.shade(0.3f, 0.3f, view, light, out, s);
        CHECK(out[0] == 0);
        CHECK(out[1] == 0);
        CHECK(out[2] == 0);
    }
    const TexelShader::LightContraction dark = shader.contract_light(below);
    CHECK(dark.dark);
    out[0] = 1;
    shader.shade(dark, 0.3f, 0.3f, up, out, s);
    CHECK(out[0] == 0);
    shader.shade(0.3f, 0.3f, up, Vector3f(0.1f, 0, 1).normalized(), out, s);
    CHECK(out[0] > 0);  // and not black just above it
}

TEST_CASE("TexelShader mipmaps: each level is the 2 x 2 average of the one below") {
    const TensorTexture m = small_model(0);  // 8 × 6 → 4 × 3 → 2 × 1 → 1 × 1
    const TexelShader shader(m);
    REQUIRE(shader.levels() == 4);
    TexelShader::Scratch s;
    const Vector3f view = Vector3f(0.2f, -0.3f, 0.9f).normalized();
    const Vector3f light = Vector3f(-0.4f, 0.1f, 0.8f).normalized();
    const TexelShader::LightContraction lc = shader.contract_light(light);
    for (int y = 0; y < 3; ++y)
        for (int x = 0; x < 4; ++x) {
            // Level-1 texel (x, y) covers level-0 texels 2x, 2x+1 × 2y, 2y+1.
            float want[3] = {0, 0, 0}, got[3], got_lc[3], fine[3];
            for (int k = 0; k < 4; ++k) {
                const Vector2f c = texel_centre(2 * x + (k & 1), 2 * y + (k >> 1), 8, 6);
                shader.shade(c.x(), c.y(), view, light, fine, s, 0.0f);
                for (int ch = 0; ch < 3; ++ch) want[ch] += 0.25f * fine[ch];
            }
            const Vector2f c1 = texel_centre(x, y, 4, 3);
            shader.shade(c1.x(), c1.y(), view, light, got, s, 1.0f);
            shader.shade(lc, c1.x(), c1.y(), view, got_lc, s, 1.2f);  // nearest level: 1
            for (int ch = 0; ch < 3; ++ch) {
                CHECK(got[ch] == Approx(want[ch]).margin(1e-5));
                CHECK(got_lc[ch] == Approx(want[ch]).margin(1e-5));
            }
            shader.shade(c1.x(), c1.y(), view, light, got, s, 0.4f);  // still level 0
            shader.shade(c1.x(), c1.y(), view, light, fine, s, 0.0f);
            CHECK(got[0] == fine[0]);
        }
    // The coarsest level is the texture's mean (8 and 6 halve evenly down to 2 × 1).
    float mean[3] = {0, 0, 0}, top[3], v[3];
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x) {
            const Vector2f c = texel_centre(x, y, 8, 6);
            shader.shade(c.x(), c.y(), view, light, v, s, 0.0f);
            for (int ch = 0; ch < 3; ++ch) mean[ch] += v[ch] / 48;
        }
    shader.shade(0.37f, 0.81f, view, light, top, s, 10.0f);
    for (int ch = 0; ch < 3; ++ch) CHECK(top[ch] == Approx(mean[ch]).margin(1e-5));
}
