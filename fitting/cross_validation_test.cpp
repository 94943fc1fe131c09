#include "fitting/cross_validation.h"
#include "fitting/tensor_texture.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <random>

using namespace btf;

namespace {

std::vector<Direction> rings(std::initializer_list<std::pair<double, int>> spec) {
    std::vector<Direction> d = {Direction()};
    for (auto [theta, n] : spec)
        for (int i = 0; i < n; ++i)
            d.push_back(Direction::from_spherical(Degrees(theta), Degrees(360.0 * i / n)));
    return d;
}

// A rank-(3, 2) tensor whose factors are smooth in direction (1, cos θ, x for views; 1, y
// for lights) times random images, plus Gaussian noise of `sigma`.
DataTensor low_rank(const std::vector<Direction>& views, const std::vector<Direction>& lights,
                    double sigma) {
    const int V = int(views.size()), L = int(lights.size());
    DataTensor D(V, L, 8, 8, 1, 64);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.2, 1);
    std::normal_distribution<double> noise(0, sigma);
    std::vector<std::vector<double>> img(6, std::vector<double>(64));
    for (auto& im : img)
        for (double& x : im) x = u(rng);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) {
            const Direction &a = views[size_t(v)], &b = lights[size_t(l)];
            const double f[3] = {1, a.z(), a.x()}, g[2] = {1, b.y()};
            for (size_t p = 0; p < 64; ++p) {
                double y = 0;
                for (int r = 0; r < 3; ++r)
                    for (int s = 0; s < 2; ++s) y += f[r] * g[s] * img[size_t(r * 2 + s)][p];
                D.at(v, l, p) = float(y + noise(rng));
            }
        }
    return D;
}

}  // namespace

TEST_CASE("Cross-validation picks the rank of a noisy low-rank tensor") {
    const auto views = rings({{20, 8}, {40, 12}, {60, 16}}), lights = rings({{25, 8}, {55, 12}});
    const DataTensor D = low_rank(views, lights, 0.01);
    CrossValidationOptions o;
    o.candidates = {{2, 2, 0}, {3, 1, 0}, {3, 2, 0}, {4, 2, 0}, {3, 3, 0}, {5, 4, 0}, {8, 6, 0}};
    o.every = 4;
    size_t reported = 0;
    o.on_candidate = [&](size_t, size_t n) {
        ++reported;
        CHECK(n == o.candidates.size());
    };
    const CrossValidation cv = cross_validate(D, views, lights, o);
    REQUIRE(cv.rows.size() == o.candidates.size());
    CHECK(reported == o.candidates.size());
    CHECK(cv.folds == 4);
    CHECK(cv.held_out_pairs > 0);
    std::string table;
    for (const auto& r : cv.rows)
        table +=
            fmt::format("({}, {}): {:.2f} dB (fit {:.2f}, at full spacing {:.2f}), {:.0f} bytes\n",
                        r.ranks.view, r.ranks.light, r.psnr_db, psnr_db(cv.peak, r.fit_rmse),
                        r.spacing_corrected_psnr_db, r.storage_bytes);
    INFO(table);
    const size_t chosen = choose_by_margin(cv, 0.25);
    CHECK(cv.rows[chosen].ranks.view == 3);
    CHECK(cv.rows[chosen].ranks.light == 2);
    // Too small ranks miss the signal by far; storage grows with the ranks.
    CHECK(cv.rows[2].psnr_db > cv.rows[0].psnr_db + 6);
    CHECK(cv.rows[2].psnr_db > cv.rows[1].psnr_db + 6);
    CHECK(cv.rows[2].storage_bytes < cv.rows[3].storage_bytes);
    // Fewer folds run, a coarser pixel grid: still a table of the same candidates.
    o.folds = 1;
    o.texel_step = 2;
    const CrossValidation quick = cross_validate(D, views, lights, o);
    std::string quick_table;
    for (const auto& r : quick.rows)
        quick_table += fmt::format("({}, {}): {:.2f} dB (fit {:.2f}, at full spacing {:.2f})\n",
                                   r.ranks.view, r.ranks.light, r.psnr_db,
                                   psnr_db(quick.peak, r.fit_rmse), r.spacing_corrected_psnr_db);
    INFO(quick_table);
    CHECK(quick.folds == 1);
    CHECK(quick.rows[choose_by_margin(quick, 0.25)].ranks.view == 3);
    // The estimate at the full spacing: the fits' own mean square plus the rest halved
    // (order 1); order 0 is the error as measured. It never exceeds the measured error nor
    // goes below the fits' own.
    for (const CrossValidationRow& r : cv.rows) {
        const double fit = r.fit_rmse * r.fit_rmse, held = r.rmse * r.rmse;
        CHECK(r.spacing_corrected_rmse * r.spacing_corrected_rmse ==
              Approx(fit < held ? fit + 0.5 * (held - fit) : held).epsilon(1e-9));
        CHECK(r.spacing_corrected_psnr_db >= r.psnr_db - 1e-9);
    }
    o.spacing_order = 0;
    o.folds = 1;
    const CrossValidation measured = cross_validate(D, views, lights, o);
    for (const CrossValidationRow& r : measured.rows)
        CHECK(r.spacing_corrected_psnr_db == Approx(r.psnr_db));
}

TEST_CASE("Cross-validation refuses settings that hold nothing out") {
    const auto views = rings({{30, 3}}), lights = rings({{30, 3}});
    const DataTensor D = low_rank(views, lights, 0);
    CrossValidationOptions o;
    o.candidates = {{1, 1, 0}};
    o.every = 8;  // more samples than any ring (or the whole set) holds
    CHECK_THROWS_AS(cross_validate(D, views, lights, o), InputError);
    o.every = 1;
    CHECK_THROWS_AS(cross_validate(D, views, lights, o), InputError);
}

TEST_CASE("Cross-validation scores pixel ranks: enough pixel components hold the signal") {
    const auto views = rings({{20, 8}, {40, 12}, {60, 16}}), lights = rings({{25, 8}, {55, 12}});
    // Rank (3, 2): a basis of 6 images, so pixel rank 6 loses nothing and 2 a lot.
    const DataTensor D = low_rank(views, lights, 0.01);
    CrossValidationOptions o;
    o.candidates = {{5, 4, 0}, {5, 4, 2}, {5, 4, 6}};
    o.every = 4;
    o.folds = 1;
    const CrossValidation cv = cross_validate(D, views, lights, o);
    REQUIRE(cv.rows.size() == 3);
    CHECK(cv.rows[2].psnr_db == Approx(cv.rows[0].psnr_db).margin(0.3));
    CHECK(cv.rows[1].psnr_db < cv.rows[0].psnr_db - 6);
    CHECK(cv.rows[1].fit_rmse > 2 * cv.rows[0].fit_rmse);
    for (size_t i = 0; i < 3; ++i)
        CHECK(cv.rows[i].storage_bytes ==
              ttex_half_bytes(D.views(), D.lights(), D.pixels(), o.candidates[i]));
    CHECK(format_cross_validation(cv, 2).find("* (5, 4, 6) ") != std::string::npos);
}

TEST_CASE("pixel_rank_grid adds the full ranks with pixel ranks that halve the storage") {
    const std::vector<TuckerRanks> grid = {{9, 5, 0}, {37, 21, 0}};
    const std::vector<TuckerRanks> g = pixel_rank_grid(grid, 37, 21, 64 * 64 * 3);
    REQUIRE(g.size() == 7);
    CHECK(g[0].view == 9);
    CHECK(g[1].pixel == 0);
    const int expected[] = {16, 32, 64, 128, 256};
    for (int i = 0; i < 5; ++i) {
        CHECK(g[size_t(i) + 2].view == 37);
        CHECK(g[size_t(i) + 2].light == 21);
        CHECK(g[size_t(i) + 2].pixel == expected[i]);
        CHECK(2 * ttex_half_bytes(37, 21, 64 * 64 * 3, g[size_t(i) + 2]) <=
              ttex_half_bytes(37, 21, 64 * 64 * 3, {37, 21, 0}));
    }
    // Tiny images: a truncated pixel mode would not halve anything.
    CHECK(pixel_rank_grid(grid, 37, 21, 64).size() == 2);
}
