#include "fitting/completion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

#include "core/error.h"
#include "fitting/interpolation.h"

namespace btf {

namespace {

using Sample = std::pair<int, int>;

double squared_norm(const float* a, size_t n) {
    double e = 0;
    for (size_t i = 0; i < n; ++i) e += double(a[i]) * a[i];
    return e;
}
double squared_distance(const float* a, const float* b, size_t n) {
    double e = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = double(a[i]) - b[i];
        e += d * d;
    }
    return e;
}

// Interpolation of the known samples along one mode at `at`: into out, false if none.
bool interpolate_along(const DataTensor& D, const std::vector<Direction>& dirs,
                       const std::vector<int>& known, const Direction& at,
                       const std::function<void(int, float*)>& image, float* out) {
    if (known.empty()) return false;
    std::vector<Direction> d;
    for (int i : known) d.push_back(dirs[size_t(i)]);
    const InterpolationWeights w = SphericalTriangulation(d).weights(at);
    const size_t P = D.pixels();
    std::vector<float> img(P);
    std::fill(out, out + P, 0.0f);
    for (int k = 0; k < w.count; ++k) {
        image(known[size_t(w.index[size_t(k)])], img.data());
        const float wk = float(w.weight[size_t(k)]);
        for (size_t p = 0; p < P; ++p) out[p] += wk * img[p];
    }
    return true;
}

}  // namespace

std::vector<Sample> held_out_samples(std::vector<Sample> present, size_t missing, size_t at_most) {
    if (present.size() < 20) return {};
    std::mt19937 rng(20240917);
    std::shuffle(present.begin(), present.end(), rng);
    present.resize(
        std::min(at_most, std::clamp(missing, present.size() / 30, present.size() / 10)));
    return present;
}

void pixel_mean_fill(const DataTensor& D, const std::vector<Sample>& from, float* out) {
    const size_t P = D.pixels();
    std::vector<double> sum(P, 0.0);
    std::vector<float> img(P);
    for (auto [v, l] : from) {
        D.get_image(v, l, img.data());
        for (size_t p = 0; p < P; ++p) sum[p] += img[p];
    }
    for (size_t p = 0; p < P; ++p)
        out[p] = from.empty() ? 0.0f : std::max(0.0f, float(sum[p] / double(from.size())));
}

bool neighbour_fill(const DataTensor& D, const std::vector<Direction>& views,
                    const std::vector<Direction>& lights, const std::vector<char>& known, int v,
                    int l, float* out) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    std::vector<int> kv, kl;
    for (int vv = 0; vv < V; ++vv)
        if (vv != v && known[size_t(vv) * size_t(L) + size_t(l)]) kv.push_back(vv);
    for (int ll = 0; ll < L; ++ll)
        if (ll != l && known[size_t(v) * size_t(L) + size_t(ll)]) kl.push_back(ll);
    std::vector<float> a(P), b(P);
    const bool has_a = interpolate_along(
        D, views, kv, views[size_t(v)], [&](int i, float* o) { D.get_image(i, l, o); }, a.data());
    const bool has_b = interpolate_along(
        D, lights, kl, lights[size_t(l)], [&](int i, float* o) { D.get_image(v, i, o); }, b.data());
    if (!has_a && !has_b) return false;
    for (size_t p = 0; p < P; ++p)
        out[p] = std::max(0.0f, has_a && has_b ? 0.5f * (a[p] + b[p]) : (has_a ? a[p] : b[p]));
    return true;
}

TuckerModel fit_with_heldout_completion(DataTensor& D, const std::vector<Direction>& views,
                                        const std::vector<Direction>& lights,
                                        const TuckerOptions& options, FitReport* report,
                                        CompletionReport* completion) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    std::vector<Sample> missing, present;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) (D.present(v, l) ? present : missing).emplace_back(v, l);
    if (present.empty()) throw InputError("", "no captured samples to fit");
    CompletionReport c;
    // Energy per sample of the measured values, to make the model's departure from the fill
    // relative to what the truth there is expected to hold (a fill is smoother than it).
    double sample_energy = 0;
    c.missing = missing.size();
    c.present = present.size();
    c.present_peak = D.max_abs(true);

    if (!missing.empty()) {
        const std::vector<Sample> hidden = held_out_samples(present, missing.size());
        c.held_out = hidden.size();
        std::vector<char> known(size_t(V) * size_t(L), 0);
        for (auto [v, l] : present) known[size_t(v) * size_t(L) + size_t(l)] = 1;
        for (auto [v, l] : hidden) known[size_t(v) * size_t(L) + size_t(l)] = 0;
        std::vector<Sample> known_list;
        for (auto [v, l] : present)
            if (known[size_t(v) * size_t(L) + size_t(l)]) known_list.push_back({v, l});

        // Filled set: hidden first, then missing. truth: the hidden samples' values.
        std::vector<Sample> filled = hidden;
        filled.insert(filled.end(), missing.begin(), missing.end());
        const size_t F = filled.size(), H = hidden.size();
        std::vector<float> truth(H * P), mean(P), neighbours(F * P), simple(F * P), best(F * P),
            recon(P);
        for (size_t i = 0; i < H; ++i)
            D.get_image(hidden[i].first, hidden[i].second, truth.data() + i * P);
        double truth_energy = 0;
        for (size_t i = 0; i < H; ++i) truth_energy += squared_norm(truth.data() + i * P, P);
        if (H > 0) sample_energy = truth_energy / double(H);
        pixel_mean_fill(D, known_list, mean.data());
        for (size_t i = 0; i < F; ++i)
            if (!neighbour_fill(D, views, lights, known, filled[i].first, filled[i].second,
                                neighbours.data() + i * P))
                std::copy(mean.begin(), mean.end(), neighbours.begin() + ptrdiff_t(i * P));
        // Relative error on the hidden samples of a fill laid out like `filled`.
        auto hidden_error = [&](const std::function<const float*(size_t)>& fill) {
            if (H == 0) return 0.0;
            double e = 0;
            for (size_t i = 0; i < H; ++i) e += squared_distance(fill(i), truth.data() + i * P, P);
            return truth_energy > 0 ? std::sqrt(e / truth_energy) : std::sqrt(e);
        };
        c.mean_error = hidden_error([&](size_t) { return mean.data(); });
        c.neighbour_error = hidden_error([&](size_t i) { return neighbours.data() + i * P; });
        const bool use_mean = c.mean_error < c.neighbour_error;
        for (size_t i = 0; i < F; ++i)
            std::copy_n(use_mean ? mean.data() : neighbours.data() + i * P, P,
                        simple.begin() + ptrdiff_t(i * P));
        for (size_t i = 0; i < F; ++i)
            D.set_image(filled[i].first, filled[i].second, simple.data() + i * P);

        // Alternating fit and refill. After fit k (to the fill f_k-1) the reconstruction
        // at all filled samples is what a model fitted to f_k-1 predicts there: scored at the
        // hidden ones, and the best prediction kept (early stopping; f_0 is the simple fill).
        std::vector<float> fills(F * P), predicted;
        int since_best = 0;
        double best_error = std::numeric_limits<double>::infinity(), last = best_error;
        TuckerModel model;
        for (int fit = 1; H > 0 && fit <= options.completion_max_iterations; ++fit) {
            check_cancel(options.cancel, "fit");
            model = fit_tucker(D, options, nullptr, std::move(model.basis));
            for (size_t i = 0; i < F; ++i) {
                model.reconstruct(filled[i].first, filled[i].second, recon.data());
                for (size_t p = 0; p < P; ++p) fills[i * P + p] = std::max(0.0f, recon[p]);
            }
            c.fits = fit;
            const double e = hidden_error([&](size_t i) { return fills.data() + i * P; });
            if (options.on_completion_step) options.on_completion_step(fit, e);
            if (e < best_error) {
                best_error = e, c.chosen_fit = fit, since_best = 0;
                predicted = fills;
            } else {
                ++since_best;
            }
            // Stop when the hidden samples' error stops improving (overfitting sets in) or
            // settles.
            if (options.completion_early_stop &&
                (since_best >= 2 || last - e < options.completion_tolerance * e))
                break;
            last = e;
            for (size_t i = 0; i < F; ++i)
                D.set_image(filled[i].first, filled[i].second, fills.data() + i * P);
        }
        c.completion_error = best_error;

        // The candidates, each laid out like `filled`: the simple fills, the completion's best
        // prediction, and their least-squares blend on the hidden samples (weights fitted on
        // one half of them and scored on the other, both ways, so its error is not
        // optimistic; then refitted on all).
        std::vector<std::function<float(size_t, size_t)>> cand = {
            [&](size_t, size_t p) { return mean[p]; },
            [&](size_t i, size_t p) { return neighbours[i * P + p]; }};
        if (!predicted.empty())
            cand.push_back([&](size_t i, size_t p) { return predicted[i * P + p]; });
        const int K = int(cand.size());
        auto blend_weights = [&](size_t parity) {  // parity 2: all hidden samples
            Eigen::MatrixXd G = Eigen::MatrixXd::Zero(K, K);
            Eigen::VectorXd b = Eigen::VectorXd::Zero(K);
            std::vector<double> x(static_cast<size_t>(K));
            for (size_t i = 0; i < H; ++i) {
                if (parity < 2 && i % 2 != parity) continue;
                for (size_t p = 0; p < P; ++p) {
                    for (int k = 0; k < K; ++k) x[size_t(k)] = cand[size_t(k)](i, p);
                    for (int a = 0; a < K; ++a) {
                        b(a) += x[size_t(a)] * truth[i * P + p];
                        for (int k = 0; k <= a; ++k) G(a, k) += x[size_t(a)] * x[size_t(k)];
                    }
                }
            }
            G = G.selfadjointView<Eigen::Lower>();
            G.diagonal().array() += 1e-9 * std::max(1e-30, G.trace());
            return Eigen::VectorXd(G.ldlt().solve(b));
        };
        auto blend_value = [&](const Eigen::VectorXd& w, size_t i, size_t p) {
            double y = 0;
            for (int k = 0; k < K; ++k) y += w(k) * cand[size_t(k)](i, p);
            return std::max(0.0f, float(y));
        };
        double blend_residual = 0;
        if (H >= 4) {
            for (size_t parity = 0; parity < 2; ++parity) {
                const Eigen::VectorXd w = blend_weights(parity);
                for (size_t i = 1 - parity; i < H; i += 2)
                    for (size_t p = 0; p < P; ++p)
                        blend_residual += std::pow(blend_value(w, i, p) - truth[i * P + p], 2);
            }
            c.blend_error = truth_energy > 0 ? std::sqrt(blend_residual / truth_energy)
                                             : std::sqrt(blend_residual);
        } else {
            c.blend_error = std::numeric_limits<double>::infinity();
        }
        if (H == 0) c.completion_error = c.blend_error = std::numeric_limits<double>::infinity();

        // The best candidate on the hidden samples (ties to the simpler one).
        c.fill = use_mean ? "pixel mean" : "neighbours";
        c.estimated_error = std::min(c.mean_error, c.neighbour_error);
        std::vector<float> chosen = simple;
        Eigen::VectorXd chosen_weights;
        if (c.completion_error < c.estimated_error) {
            c.fill = "completion", c.estimated_error = c.completion_error;
            chosen = predicted;
        } else {
            c.chosen_fit = 0;
        }
        if (c.blend_error < c.estimated_error) {
            c.fill = "blend", c.estimated_error = c.blend_error;
            chosen_weights = blend_weights(2);
            c.blend_weights.assign(chosen_weights.data(),
                                   chosen_weights.data() + chosen_weights.size());
            for (size_t i = 0; i < F; ++i)
                for (size_t p = 0; p < P; ++p)
                    chosen[i * P + p] = blend_value(chosen_weights, i, p);
        }
        // The hidden samples get their measured values back; the missing ones the chosen fill,
        // whose simple parts are computed again from all the measured samples (the hidden
        // ones were only kept out to score them).
        for (size_t i = 0; i < H; ++i)
            D.set_image(hidden[i].first, hidden[i].second, truth.data() + i * P);
        if (c.fill != "completion") {
            for (auto [v, l] : hidden) known[size_t(v) * size_t(L) + size_t(l)] = 1;
            pixel_mean_fill(D, present, mean.data());
            for (size_t i = H; i < F; ++i)
                if (!neighbour_fill(D, views, lights, known, filled[i].first, filled[i].second,
                                    neighbours.data() + i * P))
                    std::copy(mean.begin(), mean.end(), neighbours.begin() + ptrdiff_t(i * P));
            for (size_t i = H; i < F; ++i) {
                float* out = chosen.data() + i * P;
                if (c.fill == "pixel mean")
                    std::copy(mean.begin(), mean.end(), out);
                else if (c.fill == "neighbours")
                    std::copy_n(neighbours.data() + i * P, P, out);
                else
                    for (size_t p = 0; p < P; ++p) out[p] = blend_value(chosen_weights, i, p);
            }
        }
        for (size_t i = H; i < F; ++i)
            D.set_image(filled[i].first, filled[i].second, chosen.data() + i * P);
    }

    FitReport fit;
    TuckerModel model = fit_tucker(D, options, &fit);
    // The model's prediction at the missing samples mixes in other samples (through the view
    // and light factors) and can drift from the chosen fill t. Correction fits: refill with
    // g + (t − prediction) (non-negative) and refit, kept while the prediction gets closer
    // to t; D's missing samples hold t again after.
    std::vector<float> target(missing.size() * P), pushed, recon_m(P);
    for (size_t i = 0; i < missing.size(); ++i)
        D.get_image(missing[i].first, missing[i].second, target.data() + i * P);
    auto gap = [&](const TuckerModel& m, std::vector<float>* next) {
        double g = 0;
        for (size_t i = 0; i < missing.size(); ++i) {
            m.reconstruct(missing[i].first, missing[i].second, recon_m.data());
            for (size_t p = 0; p < P; ++p) {
                const float t = target[i * P + p], d = t - recon_m[p];
                g += double(d) * d;
                if (next) {
                    float& x = (*next)[i * P + p];
                    x = std::max(0.0f, x + d);
                }
            }
        }
        return g;
    };
    if (!missing.empty()) {
        std::vector<float> current = target;
        double best_gap = gap(model, nullptr);
        for (int k = 0; k < options.completion_corrections; ++k) {
            check_cancel(options.cancel, "fit");
            std::vector<float> next = current;
            gap(model, &next);
            for (size_t i = 0; i < missing.size(); ++i)
                D.set_image(missing[i].first, missing[i].second, next.data() + i * P);
            FitReport trial_report;
            TuckerModel trial = fit_tucker(D, options, &trial_report);
            const double g = gap(trial, nullptr);
            if (!(g < best_gap)) break;
            best_gap = g, model = std::move(trial), fit = trial_report, current = std::move(next);
            ++c.corrections;
        }
        for (size_t i = 0; i < missing.size(); ++i)
            D.set_image(missing[i].first, missing[i].second, current.data() + i * P);
        pushed = std::move(current);
        const double energy = sample_energy > 0 ? sample_energy * double(missing.size())
                                                : squared_norm(target.data(), target.size());
        c.model_gap = energy > 0 ? std::sqrt(best_gap / energy) : 0.0;
    }
    c.model_error = std::hypot(c.estimated_error, c.model_gap);
    // Present-only figures: the whole tensor's, less the filled samples' share.
    double fill_energy = 0, fill_residual = 0;
    std::vector<float> image(P), recon(P);
    for (auto [v, l] : missing) {
        D.get_image(v, l, image.data());
        model.reconstruct(v, l, recon.data());
        fill_energy += squared_norm(image.data(), P);
        fill_residual += squared_distance(image.data(), recon.data(), P);
    }
    c.present_energy = std::max(0.0, fit.data_energy - fill_energy);
    c.present_residual = std::max(0.0, fit.residual_energy - fill_residual);
    if (!pushed.empty())
        for (size_t i = 0; i < missing.size(); ++i)
            D.set_image(missing[i].first, missing[i].second, target.data() + i * P);
    fit.missing = missing.size();
    fit.completion_iterations = c.fits;
    fit.completion_change = c.model_error;
    if (report) *report = fit;
    if (completion) *completion = c;
    return model;
}

}  // namespace btf
