// Novel directions from simulated captures: a flat Lambertian plane fitted on the default
// 777-pair sampling and synthesized at unsampled directions inside the sampled cap must
// give ρ/π·cos θ_l (the ring interpolation's job; the triangulation misses by a few %);
// and samples missing from a coins capture are predicted by the completed model (at ranks
// that hold its data) at least as well as by the simple fills, never negative.
#include <catch2/catch.hpp>
#include <cmath>
#include <functional>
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
    std::vector<float> mean(P);
    pixel_mean_fill(c.tensor, present, mean.data());
    // Relative error over the missing samples of a prediction of each.
    auto relative_error = [&](const std::function<void(int, int, float*)>& predict) {
        std::vector<float> want(P), got(P);
        double e = 0, energy = 0;
        for (auto [v, l] : missing) {
            truth.get_image(v, l, want.data());
            predict(v, l, got.data());
            for (size_t p = 0; p < P; ++p)
                e += std::pow(got[p] - want[p], 2), energy += std::pow(want[p], 2);
        }
        return std::sqrt(e / energy);
    };
    const double r_mean =
        relative_error([&](int, int, float* out) { std::copy(mean.begin(), mean.end(), out); });
    const double r_neighbours = relative_error([&](int v, int l, float* out) {
        REQUIRE(neighbour_fill(truth, c.views, c.lights, known, v, l, out));
    });
    struct Completed {
        double model = 0, fill = 0;
        float lowest = 0;
        FitStatistics stats;
    };
    auto complete = [&](const TuckerRanks& ranks) {
        TuckerOptions o;
        o.ranks = ranks;
        o.completion_max_iterations = 20;
        DataTensor D = c.tensor;
        const TensorTexture m = fit_tensor_texture(D, c.views, c.lights, o);
        const Synthesizer synth(m);
        Completed r;
        r.stats = m.stats;
        r.model = relative_error([&](int v, int l, float* out) {
            synth.render(c.views[size_t(v)], c.lights[size_t(l)], out);
            for (size_t p = 0; p < P; ++p) r.lowest = std::min(r.lowest, out[p]);
        });
        r.fill = relative_error([&](int v, int l, float* out) {
            D.get_image(v, l, out);  // the fill itself
            for (size_t p = 0; p < P; ++p) r.lowest = std::min(r.lowest, out[p]);
        });
        return r;
    };
    TuckerOptions o;
    o.ranks = TuckerRanks{12, 8, 0};
    o.completion_max_iterations = 20;
    DataTensor old_style = c.tensor;
    const TuckerModel old_model = fit_with_completion(old_style, o);
    const double r_old =
        relative_error([&](int v, int l, float* out) { old_model.reconstruct(v, l, out); });
    // At full rank the model holds its data, the fill included: its prediction at the missing
    // samples is the chosen fill (the candidate that scored best on measured samples hidden
    // from it, here the blend of pixel mean, neighbours and completion), which is at least as
    // good as the better simple fill on the truly missing samples (measured: 0.859 against
    // 0.868 and 0.902).
    const Completed full = complete(TuckerRanks{V, L, 0});
    // At ranks (12, 8) the model cannot hold even its measured samples (relative error 0.70
    // on this aliased 16² capture): its prediction departs from the fill by its truncation
    // (0.16), which completion estimates beside the fill's own error (measured: the model
    // 0.866, expected 0.899).
    const Completed low = complete(TuckerRanks{12, 8, 0});
    INFO("relative error on the missing samples: pixel mean "
         << r_mean << ", neighbours " << r_neighbours << "; full rank: model " << full.model
         << ", fill " << full.fill << " (" << full.stats.completion_fill
         << ", expected model error " << full.stats.completion_change << "); ranks (12, 8): model "
         << low.model << ", fill " << low.fill << " (" << low.stats.completion_fill << ", expected "
         << low.stats.completion_change << "); alternating fit and fill " << r_old);
    CHECK(full.fill <= std::min(r_mean, r_neighbours));
    CHECK(full.model <= std::min(r_mean, r_neighbours));
    CHECK(full.lowest >= 0.0f);
    CHECK(full.stats.completion_change == Approx(full.model).epsilon(0.05));
    // Far better than alternating fit and fill to convergence (which overfits), better than
    // the pixel mean, non-negative, and the expected error close to the true one.
    CHECK(low.fill <= std::min(r_mean, r_neighbours));
    CHECK(low.model < 0.75 * r_old);
    CHECK(low.model < r_mean);
    CHECK(low.lowest >= 0.0f);
    CHECK(low.stats.completion_change == Approx(low.model).epsilon(0.05));
    // Statistics over the present samples, and the expected error beside them.
    CHECK(low.stats.missing == missing.size());
    CHECK(low.stats.completion_held_out > 0);
    CHECK(low.stats.peak == Approx(c.tensor.max_abs(true)));
}
