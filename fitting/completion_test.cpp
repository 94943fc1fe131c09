#include "fitting/completion.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <random>

#include "fitting/tensor_texture.h"

using namespace btf;

namespace {

std::vector<Direction> ring_set(double t1, int n1, double t2, int n2) {
    std::vector<Direction> d = {Direction()};
    for (int i = 0; i < n1; ++i)
        d.push_back(Direction::from_spherical(Degrees(t1), Degrees(360.0 * i / n1)));
    for (int i = 0; i < n2; ++i)
        d.push_back(Direction::from_spherical(Degrees(t2), Degrees(15 + 360.0 * i / n2)));
    return d;
}

}  // namespace

TEST_CASE("Completion recovers the missing samples of a low-rank tensor") {
    const auto views = ring_set(30, 8, 60, 12), lights = ring_set(35, 6, 65, 8);
    const int V = int(views.size()), L = int(lights.size());
    DataTensor D(V, L, 6, 6, 1, 16);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(0.2, 1);
    // Rank (2, 2): two view and two light profiles times random non-negative images.
    std::vector<double> img0(36), img1(36);
    for (size_t p = 0; p < 36; ++p) img0[p] = u(rng), img1[p] = u(rng);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            for (size_t p = 0; p < 36; ++p)
                D.at(v, l, p) =
                    float(views[size_t(v)].z() * lights[size_t(l)].z() * img0[p] +
                          (1 + views[size_t(v)].x()) * (1 + lights[size_t(l)].y()) * img1[p]);
    const DataTensor truth = D;
    std::vector<std::pair<int, int>> missing;
    for (int i = 0; i < 30; ++i) {
        const int v = int(rng() % unsigned(V)), l = int(rng() % unsigned(L));
        if (!D.present(v, l)) continue;
        D.set_present(v, l, false);
        missing.emplace_back(v, l);
    }
    TuckerOptions o;
    o.ranks = TuckerRanks{2, 2, 0};
    o.completion_max_iterations = 50;
    FitReport fr;
    CompletionReport c;
    const TuckerModel m = fit_with_heldout_completion(D, views, lights, o, &fr, &c);
    CHECK(c.missing == missing.size());
    CHECK(c.held_out > 0);
    CHECK(c.fill == "completion");
    CHECK(c.estimated_error < 0.01);
    CHECK(c.estimated_error < 0.2 * std::min(c.mean_error, c.neighbour_error));
    double e = 0, n = 0;
    std::vector<float> got(36), want(36);
    for (auto [v, l] : missing) {
        D.get_image(v, l, got.data());
        truth.get_image(v, l, want.data());
        for (size_t p = 0; p < 36; ++p) e += std::pow(got[p] - want[p], 2), n += want[p] * want[p];
    }
    CHECK(std::sqrt(e / n) < 0.01);
    // Presence flags are kept; statistics are over the present samples.
    CHECK(D.missing_count() == missing.size());
    CHECK(c.present == size_t(V * L) - missing.size());
    CHECK(c.present_residual / c.present_energy < 1e-5);
}
