// Novel directions from simulated captures: a flat Lambertian plane fitted on the default
// 777-pair sampling and synthesized at unsampled directions inside the sampled cap must
// give ρ/π·cos θ_l (the ring interpolation's job; the triangulation misses by a few %).
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "core/sampling.h"
#include "fitting/synthesis.h"
#include "fitting/tensor_texture.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"

using namespace btf;

namespace {

struct Capture {
    DataTensor tensor;
    std::vector<Direction> views, lights;
};

Capture render_capture(const std::string& surface, const Sampling& s, int size) {
    RenderOptions ro;
    ro.size = size;
    ro.spp = 1;
    const Renderer renderer(make_surface(surface), ro);
    Capture c;
    for (const auto& v : s.views) c.views.push_back(v.direction);
    for (const auto& l : s.lights) c.lights.push_back(l.direction);
    const int V = int(c.views.size()), L = int(c.lights.size());
    c.tensor = DataTensor(V, L, renderer.image_width(), renderer.image_height(), 3, 4096);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) {
            const Image im =
                renderer.render(c.views[size_t(v)], c.lights[size_t(l)], uint64_t(v * 1000 + l));
            c.tensor.set_image(v, l, im.data());
        }
    return c;
}

}  // namespace

TEST_CASE("A flat Lambertian plane synthesizes rho/pi cos(theta_l) at unsampled directions") {
    const double albedo = 0.6;
    const Capture c =
        render_capture("flat:size=8,albedo=0.6", load_sampling("tensortextures-777"), 8);
    TuckerOptions o;
    o.ranks = TuckerRanks{3, 3, 0};
    const TensorTexture m = fit_tensor_texture(c.tensor, c.views, c.lights, o);
    const Synthesizer rings(m), triangles(m, InterpolationScheme::Triangulation);
    REQUIRE(rings.light_interpolator().scheme() == InterpolationScheme::Rings);
    REQUIRE(rings.view_interpolator().scheme() == InterpolationScheme::Rings);
    std::mt19937 rng(17);
    std::uniform_real_distribution<double> u(0, 1);
    const double cap = 75 * std::numbers::pi / 180;
    double worst_rings = 0, worst_triangles = 0;
    std::vector<float> got(m.pixels());
    for (int i = 0; i < 300; ++i) {
        // Uniform over the cap's solid angle, never on a sample (probability zero).
        auto random_direction = [&] {
            return Direction::from_spherical(Radians(std::acos(1 - u(rng) * (1 - std::cos(cap)))),
                                             Radians(2 * std::numbers::pi * u(rng)));
        };
        const Direction view = random_direction(), light = random_direction();
        const double want = albedo / std::numbers::pi * light.z();
        rings.render(view, light, got.data());
        for (float g : got) worst_rings = std::max(worst_rings, std::abs(g / want - 1));
        triangles.render(view, light, got.data());
        for (float g : got) worst_triangles = std::max(worst_triangles, std::abs(g / want - 1));
    }
    INFO("worst relative error: rings " << worst_rings << ", triangulation " << worst_triangles);
    CHECK(worst_rings < 0.01);
    CHECK(worst_rings < 0.5 * worst_triangles);
}
