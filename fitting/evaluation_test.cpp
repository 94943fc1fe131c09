#include "fitting/evaluation.h"

#include <catch2/catch.hpp>

using namespace btf;

namespace {

std::vector<Direction> ring_set(double t1, int n1, double t2, int n2, double offset) {
    std::vector<Direction> d = {Direction::from_spherical(Degrees(0), Degrees(0))};
    for (int i = 0; i < n1; ++i)
        d.push_back(Direction::from_spherical(Degrees(t1), Degrees(offset + 360.0 * i / n1)));
    for (int i = 0; i < n2; ++i)
        d.push_back(Direction::from_spherical(Degrees(t2), Degrees(360.0 * i / n2)));
    return d;
}

// A smooth field over (view, light, pixel), measured at the given directions.
DatasetTensor measure(const std::vector<Direction>& views, const std::vector<Direction>& lights) {
    DatasetTensor d{DataTensor(int(views.size()), int(lights.size()), 6, 5, 3, 32), views, lights};
    for (int v = 0; v < d.tensor.views(); ++v)
        for (int l = 0; l < d.tensor.lights(); ++l)
            for (size_t p = 0; p < d.tensor.pixels(); ++p) {
                const Direction &a = views[size_t(v)], &b = lights[size_t(l)];
                const double q = double(p);
                d.tensor.at(v, l, p) = float(
                    (1 + 0.05 * double(p % 7)) * (0.2 + a.z() * b.z()) +
                    0.1 * a.x() * b.y() * double(p % 3) + 0.3 * std::pow(a.z(), 8) * std::sin(q) +
                    0.2 * a.y() * a.y() * std::pow(b.z(), 5) * std::cos(0.7 * q) +
                    0.2 * std::exp(-4 * (1 - a.dot(b))) * (1 + std::sin(1.3 * q)));
            }
    return d;
}

TensorTexture fitted(const DatasetTensor& train, int rv, int rl) {
    TuckerOptions o;
    o.ranks = TuckerRanks{rv, rl, 0};
    DataTensor copy = train.tensor;
    return fit_tensor_texture(copy, train.views, train.lights, o);
}

}  // namespace

TEST_CASE("Evaluation at the training samples: exact baselines, PCA at equal storage") {
    DatasetTensor train = measure(ring_set(30, 6, 60, 8, 0), ring_set(40, 5, 70, 6, 10));
    const TensorTexture model = fitted(train, 4, 3);
    const Evaluation e = evaluate_model(model, train, &train);
    REQUIRE(e.methods.size() == 4);
    CHECK(e.samples.size() == 15 * 12);
    const size_t P = model.pixels(), N = 15 * 12;
    const MethodSummary &tt = e.methods[0], &pca = e.methods[1];
    CHECK(tt.stored_values == 15 * 4 + 12 * 3 + 12 * P);
    // Equal storage: the largest PCA rank that does not exceed the model's size.
    CHECK(pca.stored_values <= tt.stored_values);
    CHECK(pca.stored_values + P + N > tt.stored_values);
    CHECK(tt.compression == Approx(double(N * P) / double(tt.stored_values)));
    // The model's error equals what the fit reported.
    CHECK(tt.rmse == Approx(model.stats.rmse).epsilon(1e-3));
    CHECK(tt.rmse > 0);
    CHECK(e.methods[2].rmse == 0.0);  // nearest sample: the sample itself
    CHECK(e.methods[3].rmse < 1e-6);  // blending: weight 1 on the sample
    CHECK(format_evaluation(e, true).find("pca-") != std::string::npos);
    CHECK(evaluation_csv(e).find("tensortexture_rmse") != std::string::npos);
}

TEST_CASE("Held-out directions: a full-rank model synthesises exactly the blend") {
    DatasetTensor train = measure(ring_set(30, 6, 60, 8, 0), ring_set(40, 5, 70, 6, 10));
    const TensorTexture model = fitted(train, 15, 12);
    // Novel directions between and beyond the samples.
    const DatasetTensor test = measure(ring_set(20, 3, 75, 4, 17), ring_set(55, 3, 80, 2, 33));
    const Evaluation e = evaluate_model(model, test, &train);
    const double tt = e.methods[0].rmse, blend = e.methods[3].rmse, nearest = e.methods[2].rmse;
    CHECK(tt == Approx(blend).epsilon(1e-4));
    CHECK(blend < nearest);  // interpolating beats picking one sample on a smooth field
    CHECK(tt > 0);
    // Without training images only the model is scored.
    const Evaluation alone = evaluate_model(model, test, nullptr);
    CHECK(alone.methods.size() == 1);
    CHECK(alone.methods[0].rmse == Approx(tt));
}

TEST_CASE("A PCA cache gives the same baseline across a rank sweep as fresh decompositions") {
    DatasetTensor train = measure(ring_set(30, 6, 60, 8, 0), ring_set(40, 5, 70, 6, 10));
    const DatasetTensor test = measure(ring_set(20, 3, 75, 4, 17), ring_set(55, 3, 80, 2, 33));
    EvaluationOptions cached;
    cached.pca_cache = make_pca_cache();
    for (auto [rv, rl] : {std::pair{3, 2}, std::pair{8, 6}, std::pair{15, 12}}) {
        const TensorTexture model = fitted(train, rv, rl);
        for (const DatasetTensor* t : {static_cast<const DatasetTensor*>(&train), &test}) {
            const Evaluation fresh = evaluate_model(model, *t, &train);
            const Evaluation reused = evaluate_model(model, *t, &train, cached);
            REQUIRE(fresh.pca_components == reused.pca_components);
            CHECK(reused.methods[1].name == fresh.methods[1].name);
            CHECK(reused.methods[1].rmse == Approx(fresh.methods[1].rmse).epsilon(1e-9));
        }
    }
}
