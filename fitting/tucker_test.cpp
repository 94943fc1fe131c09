#include "fitting/tucker.h"

#include <catch2/catch.hpp>
#include <random>

using namespace btf;

namespace {

DataTensor random_tensor(int V, int L, int w, int h, int c, unsigned seed, size_t block = 48) {
    DataTensor D(V, L, w, h, c, block);
    std::mt19937 rng(seed);
    std::normal_distribution<float> g;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            for (size_t p = 0; p < D.pixels(); ++p) D.at(v, l, p) = g(rng);
    return D;
}

// D = G ×_view A ×_light B with a random core G (rv × rl × P) plus optional noise.
DataTensor low_rank_tensor(int V, int L, int w, int h, int rv, int rl, unsigned seed,
                           float noise = 0) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> g;
    Eigen::MatrixXf A(V, rv), B(L, rl);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
    for (int i = 0; i < B.size(); ++i) B.data()[i] = g(rng);
    DataTensor D(V, L, w, h, 1, 32);
    const size_t P = D.pixels();
    std::vector<float> img(P);
    std::vector<float> core(size_t(rv) * rl * P);
    for (float& v : core) v = g(rng);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) {
            std::fill(img.begin(), img.end(), 0.0f);
            for (int r = 0; r < rv; ++r)
                for (int s = 0; s < rl; ++s) {
                    const float w8 = A(v, r) * B(l, s);
                    const float* src = core.data() + (size_t(r) * rl + s) * P;
                    for (size_t p = 0; p < P; ++p) img[p] += w8 * src[p];
                }
            for (size_t p = 0; p < P; ++p) img[p] += noise * g(rng);
            D.set_image(v, l, img.data());
        }
    return D;
}

double residual(const DataTensor& D, const TuckerModel& m) {
    std::vector<float> img(D.pixels());
    double e = 0;
    for (int v = 0; v < D.views(); ++v)
        for (int l = 0; l < D.lights(); ++l) {
            m.reconstruct(v, l, img.data());
            for (size_t p = 0; p < D.pixels(); ++p) {
                const double d = double(img[p]) - D.at(v, l, p);
                e += d * d;
            }
        }
    return e;
}

double orthogonality_error(const Eigen::MatrixXf& U) {
    return (U.transpose() * U - Eigen::MatrixXf::Identity(U.cols(), U.cols()))
        .cwiseAbs()
        .maxCoeff();
}

}  // namespace

TEST_CASE("Mode Grams equal the Grams of the explicit unfoldings") {
    DataTensor D = random_tensor(5, 4, 7, 3, 3, 11, 16);
    Eigen::MatrixXd Dv(5, 4 * D.pixels()), Dl(4, 5 * D.pixels());
    for (int v = 0; v < 5; ++v)
        for (int l = 0; l < 4; ++l)
            for (size_t p = 0; p < D.pixels(); ++p) {
                Dv(v, l * D.pixels() + p) = D.at(v, l, p);
                Dl(l, v * D.pixels() + p) = D.at(v, l, p);
            }
    Eigen::MatrixXd Gv = Dv * Dv.transpose(), Gl = Dl * Dl.transpose();
    CHECK(D.block_count() == 4);  // 63 values in blocks of 16: a short last block
    CHECK((view_gram(D) - Gv).cwiseAbs().maxCoeff() < 1e-4 * Gv.cwiseAbs().maxCoeff());
    CHECK((light_gram(D) - Gl).cwiseAbs().maxCoeff() < 1e-4 * Gl.cwiseAbs().maxCoeff());
}

TEST_CASE("HOSVD at full ranks reconstructs exactly with orthonormal factors") {
    DataTensor D = random_tensor(6, 5, 9, 5, 3, 1);
    TuckerOptions o;
    o.ranks = TuckerRanks{6, 5, 0};
    FitReport rep;
    TuckerModel m = fit_tucker(D, o, &rep);
    CHECK(m.view_rank() == 6);
    CHECK(m.light_rank() == 5);
    const double energy = D.energy();
    CHECK(rep.data_energy == Approx(energy).epsilon(1e-5));
    CHECK(residual(D, m) < 1e-9 * energy);
    CHECK(orthogonality_error(m.U_view) < 1e-5);
    CHECK(orthogonality_error(m.U_light) < 1e-5);
    // Eigenvalues come sorted, largest first.
    for (int i = 1; i < m.spectrum_view.size(); ++i)
        CHECK(m.spectrum_view[i] <= m.spectrum_view[i - 1]);
}

TEST_CASE("The truncation order is chosen by multiply-add count") {
    // Per value, lights first at ranks (12, 8) on 37 × 21: the light Gram 21·22/2·37, the
    // light projection 8·21·37 with the view Gram 37·38/2·8, the basis 8·21·37 + 12·37·8.
    CHECK(st_hosvd_cost(37, 21, 12, 8, ModeOrder::LightFirst) ==
          231.0 * 37 + (8.0 * 21 * 37 + 703.0 * 8) + (8.0 * 21 * 37 + 12.0 * 37 * 8));
    CHECK(st_hosvd_cost(37, 21, 12, 8, ModeOrder::ViewFirst) ==
          703.0 * 21 + (12.0 * 37 * 21 + 231.0 * 12) + (8.0 * 21 * 37 + 12.0 * 37 * 8));
    CHECK(cheapest_mode_order(37, 21, TuckerRanks{12, 8, 0}) == ModeOrder::LightFirst);
    CHECK(cheapest_mode_order(21, 37, TuckerRanks{8, 12, 0}) == ModeOrder::ViewFirst);
    CHECK(cheapest_mode_order(37, 21, std::nullopt) == ModeOrder::LightFirst);
    // A light rank kept near full makes projecting the views first pay off.
    CHECK(cheapest_mode_order(37, 21, TuckerRanks{2, 21, 0}) == ModeOrder::ViewFirst);
}

TEST_CASE("Both truncation orders are exact at full ranks") {
    DataTensor D = random_tensor(6, 5, 9, 5, 3, 11);
    for (ModeOrder order : {ModeOrder::ViewFirst, ModeOrder::LightFirst}) {
        TuckerOptions o;
        o.ranks = TuckerRanks{6, 5, 0};
        o.mode_order = order;
        FitReport rep;
        TuckerModel m = fit_tucker(D, o, &rep);
        CHECK(rep.order == order);
        CHECK(residual(D, m) < 1e-9 * D.energy());
        CHECK(orthogonality_error(m.U_view) < 1e-5);
        CHECK(orthogonality_error(m.U_light) < 1e-5);
    }
}

TEST_CASE("ST-HOSVD truncation error equals the discarded eigenvalue energy") {
    DataTensor D = random_tensor(7, 6, 10, 10, 1, 2);
    for (TuckerRanks r : {TuckerRanks{3, 2, 0}, TuckerRanks{5, 4, 0}, TuckerRanks{4, 3, 5}})
        for (ModeOrder order : {ModeOrder::ViewFirst, ModeOrder::LightFirst}) {
            TuckerOptions o;
            o.ranks = r;
            o.mode_order = order;
            FitReport rep;
            TuckerModel m = fit_tucker(D, o, &rep);
            const double measured = residual(D, m);
            INFO("ranks " << r.view << "," << r.light << "," << r.pixel << " order " << int(order));
            CHECK(rep.discarded_energy == Approx(measured).epsilon(1e-4));
            CHECK(rep.residual_energy == Approx(measured).epsilon(1e-4));
            CHECK(measured > 0.1 * D.energy());  // a real truncation, not a trivial case
            if (r.pixel > 0) {
                CHECK(m.pixel_truncated());
                CHECK(m.basis.empty());
                Eigen::Map<const Eigen::MatrixXf> Up(m.U_pixel.data(), long(D.pixels()), r.pixel);
                CHECK(orthogonality_error(Up) < 1e-4);
                CHECK(m.stored_values() == size_t(7 * 4 + 6 * 3) + 5 * D.pixels() + 5 * 12);
            }
        }
}

TEST_CASE("A known low-rank tensor is recovered, ranks found by energy") {
    DataTensor D = low_rank_tensor(9, 7, 12, 10, 3, 2, 5, 1e-4f);
    TuckerOptions o;
    o.energy = 0.9999;
    FitReport rep;
    TuckerModel m = fit_tucker(D, o, &rep);
    CHECK(rep.ranks.view == 3);
    CHECK(rep.ranks.light == 2);
    CHECK(residual(D, m) < 1e-6 * D.energy());

    // HOOI from the ST-HOSVD start can only lower the error.
    TuckerOptions t;
    t.ranks = TuckerRanks{2, 1, 0};
    FitReport st, ho;
    TuckerModel ms = fit_tucker(D, t, &st);
    t.hooi_sweeps = 3;
    TuckerModel mh = fit_tucker(D, t, &ho);
    const double es = residual(D, ms), eh = residual(D, mh);
    CHECK(eh <= es * (1 + 1e-5));
    CHECK(ho.residual_energy == Approx(eh).epsilon(1e-3));
}

TEST_CASE("Completion fills missing samples of a low-rank tensor") {
    DataTensor truth = low_rank_tensor(9, 7, 16, 8, 3, 2, 9);
    DataTensor D = truth;
    const std::vector<std::pair<int, int>> holes = {{0, 0}, {2, 5}, {4, 1}, {8, 6}, {5, 3}};
    for (auto [v, l] : holes) {
        D.set_present(v, l, false);
        for (size_t p = 0; p < D.pixels(); ++p) D.at(v, l, p) = 123.0f;  // garbage in the hole
    }
    CHECK(D.missing_count() == holes.size());
    TuckerOptions o;
    o.ranks = TuckerRanks{3, 2, 0};
    o.completion_tolerance = 1e-6;
    o.completion_max_iterations = 500;
    std::vector<double> changes;
    o.on_completion_step = [&](int fits, double change) {
        CHECK(fits == int(changes.size()) + 1);
        changes.push_back(change);
    };
    FitReport rep;
    TuckerModel m = fit_with_completion(D, o, &rep);
    CHECK(int(changes.size()) == rep.completion_iterations);
    CHECK(changes.back() < changes.front());
    CHECK(rep.missing == holes.size());
    CHECK(rep.completion_iterations > 1);
    CHECK(rep.completion_change < 1e-6);
    for (auto [v, l] : holes) {
        double err = 0, norm = 0;
        for (size_t p = 0; p < D.pixels(); ++p) {
            err += std::pow(double(D.at(v, l, p)) - truth.at(v, l, p), 2);
            norm += std::pow(double(truth.at(v, l, p)), 2);
        }
        INFO("hole " << v << "," << l);
        CHECK(std::sqrt(err / norm) < 1e-3);
    }
    CHECK(residual(truth, m) < 1e-6 * truth.energy());
}

TEST_CASE("Bad ranks and energies are input errors") {
    DataTensor D = random_tensor(3, 2, 4, 4, 1, 4);
    TuckerOptions o;
    o.ranks = TuckerRanks{4, 1, 0};
    CHECK_THROWS_WITH(fit_tucker(D, o), "ranks (4, 1): view rank 4 exceeds the 3 views");
    o.ranks.reset();
    o.energy = 1.5;
    CHECK_THROWS_WITH(fit_tucker(D, o), "energy 1.5 is not in (0, 1]");
}

TEST_CASE("Row blocks: one image row per block, the same fit as the default blocks") {
    // 7 × 3 RGB: rows of 21 values, not a multiple of the 16-float vectors.
    const DataTensor D = random_tensor(6, 5, 7, 3, 3, 21);
    DataTensor R = DataTensor::with_row_blocks(6, 5, 7, 3, 3);
    REQUIRE(R.row_blocks());
    REQUIRE(!D.row_blocks());
    CHECK(R.block_count() == 3);
    CHECK(R.block_pixels() == 21);
    std::vector<float> image(D.pixels());
    for (int v = 0; v < 6; ++v)
        for (int l = 0; l < 5; ++l) {
            D.get_image(v, l, image.data());
            R.set_image(v, l, image.data());
        }
    // Row y of sample (v, l) is block y's run; value (x, c) at x · channels + c.
    CHECK(R.run(2, 4, 3)[5 * 3 + 1] == D.at(4, 3, (2 * 7 + 5) * 3 + 1));
    CHECK(R.energy() == Approx(D.energy()).epsilon(1e-6));  // float partial sums
    TuckerOptions o;
    o.ranks = TuckerRanks{4, 3, 0};
    const TuckerModel a = fit_tucker(D, o), b = fit_tucker(R, o);
    CHECK((a.U_view - b.U_view).cwiseAbs().maxCoeff() < 1e-5f);
    CHECK((a.U_light - b.U_light).cwiseAbs().maxCoeff() < 1e-5f);
    float worst = 0;
    for (size_t i = 0; i < a.basis.size(); ++i)
        worst = std::max(worst, std::abs(a.basis[i] - b.basis[i]));
    CHECK(worst < 1e-4f);
}

TEST_CASE("A fit asks its cancel check between passes and stops with Cancelled") {
    DataTensor D = random_tensor(5, 4, 6, 4, 3, 31);
    D.set_present(1, 2, false);
    TuckerOptions o;
    o.ranks = TuckerRanks{3, 2, 0};
    o.completion_tolerance = 0;  // never settles: only the iteration cap or a cancel stops
    o.completion_max_iterations = 1000;
    int asked = 0;
    o.cancel = [&] { return ++asked > 20; };
    CHECK_THROWS_AS(fit_with_completion(D, o), Cancelled);
    CHECK(asked == 21);
    o.cancel = [] { return false; };
    o.completion_max_iterations = 3;
    FitReport report;
    fit_with_completion(D, o, &report);
    CHECK(report.completion_iterations == 3);
}
