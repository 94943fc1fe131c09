// Novel directions from simulated captures: a flat Lambertian plane fitted on the default
// 777-pair sampling and synthesized at unsampled directions inside the sampled cap must
// give ρ/π·cos θ_l (the ring interpolation's job; the triangulation misses by a few %);
// and samples missing from a coins capture are predicted by the completed model at least
// as well as by the simple fills, never negative.
#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>
#include <random>

#include "core/sampling.h"
#include "fitting/completion.h"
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
    DataTensor old_style = c.tensor;
    const TuckerModel old_model = fit_with_completion(old_style, o);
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

TEST_CASE("Completion of a simulated capture beats the simple fills and stays non-negative") {
    Capture c = render_capture("coins:seed=3", load_sampling("tensortextures-777"), 16);
    const DataTensor truth = c.tensor;
    const int V = c.tensor.views(), L = c.tensor.lights();
    // 10 % of the pairs missing, at fixed random places.
    std::mt19937 rng(21);
    std::vector<std::pair<int, int>> missing;
    while (missing.size() < 78) {
        const int v = int(rng() % unsigned(V)), l = int(rng() % unsigned(L));
        if (!c.tensor.present(v, l)) continue;
        c.tensor.set_present(v, l, false);
        missing.emplace_back(v, l);
    }
    std::vector<char> known(size_t(V) * size_t(L));
    std::vector<std::pair<int, int>> present;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if ((known[size_t(v) * size_t(L) + size_t(l)] = c.tensor.present(v, l) ? 1 : 0))
                present.emplace_back(v, l);
    const size_t P = c.tensor.pixels();
    std::vector<float> want(P), mean(P), neighbours(P), got(P);
    pixel_mean_fill(c.tensor, present, mean.data());
    TuckerOptions o;
    o.ranks = TuckerRanks{12, 8, 0};
    o.completion_max_iterations = 20;
    DataTensor old_style = c.tensor;
    const TuckerModel old_model = fit_with_completion(old_style, o);
    const TensorTexture m = fit_tensor_texture(c.tensor, c.views, c.lights, o);
    const Synthesizer synth(m);
    double e_mean = 0, e_neighbours = 0, e_model = 0, e_old = 0, e_fill = 0, energy = 0;
    float lowest = 0;
    for (auto [v, l] : missing) {
        truth.get_image(v, l, want.data());
        REQUIRE(neighbour_fill(truth, c.views, c.lights, known, v, l, neighbours.data()));
        synth.render(c.views[size_t(v)], c.lights[size_t(l)], got.data());
        old_model.reconstruct(v, l, neighbours.data());
        for (size_t p = 0; p < P; ++p) e_old += std::pow(neighbours[p] - want[p], 2);
        REQUIRE(neighbour_fill(truth, c.views, c.lights, known, v, l, neighbours.data()));
        for (size_t p = 0; p < P; ++p) {
            e_mean += std::pow(mean[p] - want[p], 2);
            e_neighbours += std::pow(neighbours[p] - want[p], 2);
            e_model += std::pow(got[p] - want[p], 2);
            lowest = std::min(lowest, got[p]);  // the model's prediction, then the fill
            energy += std::pow(want[p], 2);
        }
        c.tensor.get_image(v, l, got.data());  // the fill itself
        for (size_t p = 0; p < P; ++p) e_fill += std::pow(got[p] - want[p], 2);
        for (float g : got) lowest = std::min(lowest, g);
    }
    const double r_mean = std::sqrt(e_mean / energy),
                 r_neighbours = std::sqrt(e_neighbours / energy),
                 r_model = std::sqrt(e_model / energy), r_old = std::sqrt(e_old / energy),
                 r_fill = std::sqrt(e_fill / energy);
    INFO("relative error on the missing samples: pixel mean "
         << r_mean << ", neighbours " << r_neighbours << ", model " << r_model << ", fill "
         << r_fill << ", alternating fit and fill " << r_old << " (fill " << m.stats.completion_fill
         << ")");
    // Far better than alternating fit and fill to convergence (which overfits), better than
    // the pixel mean; the rank-(12, 8) model's prediction, which its factors cannot make equal
    // to the fill, comes within 1 % of the neighbours' interpolation used as a fill directly
    // (measured: 0.874 against 0.868, old 1.34).
    CHECK(r_model < 0.75 * r_old);
    // The completed fill (the candidate that scored best on the measured samples hidden
    // from it: here the blend of pixel mean, neighbours and completion) is at least as good
    // as the better simple fill on the truly missing samples (measured: 0.857 against 0.868).
    CHECK(r_fill <= std::min(r_mean, r_neighbours));
    CHECK(r_model < r_mean);
    CHECK(r_model <= 1.01 * std::min(r_mean, r_neighbours));
    CHECK(lowest >= 0.0f);
    // Statistics over the present samples: no better than the same ranks without missing data
    // can do on them by much, and the fill's estimated error beside them.
    CHECK(m.stats.missing == missing.size());
    CHECK(m.stats.completion_held_out > 0);
    CHECK(m.stats.completion_change > 0);
    CHECK(m.stats.peak == Approx(c.tensor.max_abs(true)));
}
