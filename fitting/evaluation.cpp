#include "fitting/evaluation.h"

#include <optional>

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/progress.h"
#include "fitting/block_kernels.h"
#include "fitting/synthesis.h"

namespace btf {

namespace {

// PCA of the training images (rows j = D.sample_run(v, l)): basis images B (k × P) and each image's
// coefficients, so image j ≈ sum_q coeff(j, q) B_q.
struct Pca {
    int k = 0;
    FloatBuffer basis;
    Eigen::MatrixXf coeff;  // N × k
};

SymmetricEigen image_gram_eigen(const DataTensor& D) {
    const int N = D.views() * D.lights();
    const size_t S = D.run_stride();
    tbb::enumerable_thread_specific<std::pair<std::vector<double>, KernelScratch>> parts(
        [N] { return std::make_pair(std::vector<double>(size_t(N) * N, 0.0), KernelScratch{}); });
    tbb::parallel_for(size_t(0), D.block_count(), [&](size_t b) {
        auto& [G, scratch] = parts.local();
        add_gram(D.run(b, 0, 0), N, S, D.block_range(b).size(), G.data(), scratch);
    });
    std::vector<double> G(size_t(N) * N, 0.0);
    for (const auto& [g, s] : parts)
        for (size_t i = 0; i < G.size(); ++i) G[i] += g[i];
    symmetrize_upper(G.data(), N);
    return symmetric_eigen(Eigen::Map<Eigen::MatrixXd>(G.data(), N, N));
}

}  // namespace

struct PcaCache {
    const DataTensor* data = nullptr;
    std::optional<SymmetricEigen> eigen;
};

std::shared_ptr<PcaCache> make_pca_cache() {
    return std::make_shared<PcaCache>();
}

namespace {

Pca fit_pca(const DataTensor& D, int k, PcaCache* cache) {
    const int N = D.views() * D.lights();
    const size_t P = D.pixels(), S = D.run_stride();
    PcaCache local;
    if (!cache) cache = &local;
    if (cache->data != &D || !cache->eigen) {
        cache->eigen = image_gram_eigen(D);
        cache->data = &D;
    }
    const SymmetricEigen& e = *cache->eigen;
    Pca pca;
    pca.k = k;
    const GramFactors f = gram_factors(e, k);
    const std::vector<float>& W = f.whiten;
    pca.coeff = f.coefficients.transpose();
    pca.basis = FloatBuffer(size_t(k) * P);
    tbb::enumerable_thread_specific<KernelScratch> scratch;
    tbb::parallel_for(size_t(0), D.block_count(), [&](size_t b) {
        const PixelRange r = D.block_range(b);
        project_rows(W.data(), k, N, D.run(b, 0, 0), S, pca.basis.data() + r.begin, P, r.size(),
                     scratch.local());
    });
    return pca;
}

// Pairs (view, light) and weights for a direction pair, restricted to present training
// samples and renormalised.
std::vector<std::pair<size_t, double>> blend_weights(const DirectionInterpolator& vm,
                                                     const DirectionInterpolator& lm,
                                                     const DataTensor& D, const Direction& view,
                                                     const Direction& light) {
    const InterpolationWeights wv = vm.weights(view), wl = lm.weights(light);
    std::vector<std::pair<size_t, double>> out;
    double sum = 0;
    for (int a = 0; a < wv.count; ++a)
        for (int b = 0; b < wl.count; ++b) {
            const double w = wv.weight[a] * wl.weight[b];
            if (w == 0 || !D.present(wv.index[a], wl.index[b])) continue;
            out.emplace_back(D.sample_run(wv.index[a], wl.index[b]), w);
            sum += w;
        }
    // Cubic weights can be negative: when missing samples take most of the weight, the
    // renormalised rest would be unstable, and the caller blends nothing (nearest instead).
    if (sum < 0.5) return {};
    for (auto& p : out) p.second /= sum;
    return out;
}

void weighted_images(const DataTensor& D, const std::vector<std::pair<size_t, double>>& w,
                     float* out) {
    std::vector<float> c;
    for (const auto& p : w) c.push_back(float(p.second));
    tbb::parallel_for(size_t(0), D.block_count(), [&](size_t b) {
        const PixelRange r = D.block_range(b);
        float* y = out + r.begin;
        std::fill(y, y + r.size(), 0.0f);
        for (size_t i = 0; i < w.size(); ++i) {
            const size_t j = w[i].first;
            const float* run = D.run(b, 0, 0) + j * D.run_stride();
            for (size_t k = 0; k < r.size(); ++k) y[k] += c[i] * run[k];
        }
        for (size_t k = 0; k < r.size(); ++k) y[k] = std::max(y[k], 0.0f);
    });
}

size_t nearest_present(const DataTensor& D, const std::vector<Direction>& views,
                       const std::vector<Direction>& lights, const Direction& view,
                       const Direction& light) {
    size_t best = 0;
    double best_angle = std::numeric_limits<double>::infinity();
    for (int v = 0; v < D.views(); ++v)
        for (int l = 0; l < D.lights(); ++l) {
            if (!D.present(v, l)) continue;
            const double a =
                view.angle_to(views[size_t(v)]).value + light.angle_to(lights[size_t(l)]).value;
            if (a < best_angle) best_angle = a, best = D.sample_run(v, l);
        }
    return best;
}

double squared_error(const float* a, const float* b, size_t n) {
    double e = 0;
    for (size_t i = 0; i < n; ++i) {
        const double d = double(a[i]) - double(b[i]);
        e += d * d;
    }
    return e;
}

}  // namespace

Evaluation evaluate_model(const TensorTexture& model, const DatasetTensor& test,
                          const DatasetTensor* train, const EvaluationOptions& options) {
    const DataTensor& T = test.tensor;
    if (T.width() != model.width || T.height() != model.height || T.channels() != model.channels)
        throw InputError("scored dataset", fmt::format("images are {}x{}x{}, the model's {}x{}x{}",
                                                       T.width(), T.height(), T.channels(),
                                                       model.width, model.height, model.channels));
    const size_t P = model.pixels();
    Evaluation ev;
    ev.peak = T.max_abs(true);
    ev.baselines = train != nullptr;
    const Synthesizer synth(model, options.interpolation);

    Pca pca;
    if (train) {
        const DataTensor& D = train->tensor;
        if (D.pixels() != P || D.views() != int(model.views.size()) ||
            D.lights() != int(model.lights.size()))
            throw InputError("training dataset", "its images do not match the model's samples");
        ev.raw_values = size_t(D.views()) * D.lights() * P;
        const int N = D.views() * D.lights();
        pca = fit_pca(D, std::clamp(int(model.tucker.stored_values() / (P + size_t(N))), 1, N),
                      options.pca_cache.get());
        ev.pca_components = pca.k;
    } else {
        ev.raw_values = model.views.size() * model.lights.size() * P;
    }
    const auto add_method = [&](std::string name, size_t stored) {
        MethodSummary m;
        m.name = std::move(name);
        m.stored_values = stored;
        m.compression = double(ev.raw_values) / double(stored);
        ev.methods.push_back(m);
    };
    add_method("tensortexture", model.tucker.stored_values());
    if (train) {
        const int N = int(model.views.size() * model.lights.size());
        add_method(fmt::format("pca-{}", pca.k), size_t(pca.k) * (P + size_t(N)));
        add_method("nearest", ev.raw_values);
        add_method("blend", ev.raw_values);
    }

    std::vector<std::pair<int, int>> pairs;
    for (int v = 0; v < T.views(); ++v)
        for (int l = 0; l < T.lights(); ++l)
            if (T.present(v, l)) pairs.emplace_back(v, l);
    if (pairs.empty()) throw InputError("scored dataset", "no captured images to score");

    std::vector<double> total(ev.methods.size(), 0.0);
    std::vector<float> want(P), got(P);
    // Samples go in batches: the model's images and the PCA reconstructions of a batch are
    // each made with one read of their basis (image by image, scoring the captured set of a
    // high-rank model reads its basis hundreds of times).
    constexpr size_t kBatch = 16;
    std::vector<float> tt_images(kBatch * P), pca_images(train ? kBatch * P : 0);
    std::vector<float> pca_coeff;
    ProgressBar progress("scoring", pairs.size(), options.quiet);
    for (size_t b0 = 0; b0 < pairs.size(); b0 += kBatch) {
        const size_t count = std::min(kBatch, pairs.size() - b0);
        std::vector<PathFrame> frames;
        for (size_t i = 0; i < count; ++i) {
            const auto [v, l] = pairs[b0 + i];
            frames.push_back({test.views[size_t(v)], test.lights[size_t(l)]});
        }
        synth.render_batch(frames, tt_images.data());
        std::vector<std::vector<std::pair<size_t, double>>> blends(count);
        if (train) {
            // PCA: the blended coefficients of the same samples as the blend (equal to
            // blending the PCA reconstructions).
            pca_coeff.assign(count * size_t(pca.k), 0.0f);
            for (size_t i = 0; i < count; ++i) {
                blends[i] = blend_weights(synth.view_interpolator(), synth.light_interpolator(),
                                          train->tensor, frames[i].view, frames[i].light);
                if (blends[i].empty())
                    blends[i] = {{nearest_present(train->tensor, train->views, train->lights,
                                                  frames[i].view, frames[i].light),
                                  1.0}};
                Eigen::Map<Eigen::VectorXf> c(pca_coeff.data() + i * size_t(pca.k), pca.k);
                for (const auto& [j, wt] : blends[i])
                    c += float(wt) * pca.coeff.row(long(j)).transpose();
            }
            combine_images(pca_coeff.data(), int(count), pca.k, pca.basis.data(), P,
                           pca_images.data(), true);
        }
        for (size_t i = 0; i < count; ++i) {
            const auto [v, l] = pairs[b0 + i];
            T.get_image(v, l, want.data());
            SampleErrors s{v, l, frames[i].view, frames[i].light, {}};
            auto score = [&](const float* image) {
                const double e = squared_error(image, want.data(), P);
                total[s.rmse.size()] += e;
                s.rmse.push_back(std::sqrt(e / double(P)));
            };
            score(tt_images.data() + i * P);
            if (train) {
                const DataTensor& D = train->tensor;
                score(pca_images.data() + i * P);
                weighted_images(D,
                                {{nearest_present(D, train->views, train->lights, frames[i].view,
                                                  frames[i].light),
                                  1.0}},
                                got.data());
                score(got.data());
                weighted_images(D, blends[i], got.data());
                score(got.data());
            }
            ev.samples.push_back(std::move(s));
            progress.advance();
        }
    }
    progress.finish();
    for (size_t m = 0; m < ev.methods.size(); ++m) {
        MethodSummary& ms = ev.methods[m];
        ms.rmse = std::sqrt(total[m] / (double(pairs.size()) * double(P)));
        ms.psnr_db = psnr_db(ev.peak, ms.rmse);
        ms.worst_psnr_db = std::numeric_limits<double>::infinity();
        for (const SampleErrors& s : ev.samples)
            ms.worst_psnr_db = std::min(ms.worst_psnr_db, psnr_db(ev.peak, s.rmse[m]));
    }
    return ev;
}

bool same_samples(const TensorTexture& model, const DatasetTensor& data) {
    auto same = [](const std::vector<Direction>& a, const std::vector<Direction>& b) {
        if (a.size() != b.size()) return false;
        for (size_t i = 0; i < a.size(); ++i)
            if (a[i].angle_to(b[i]).value > 1e-6) return false;
        return true;
    };
    return same(model.views, data.views) && same(model.lights, data.lights);
}

std::string format_evaluation(const Evaluation& e, bool per_sample) {
    std::string out;
    if (per_sample) {
        out += fmt::format("{:>5} {:>5} {:>15} {:>15}", "view", "light", "view θ,φ", "light θ,φ");
        for (const MethodSummary& m : e.methods) out += fmt::format(" {:>14}", m.name + " dB");
        out += "\n";
        for (const SampleErrors& s : e.samples) {
            out += fmt::format("{:>5} {:>5} {:>7.2f},{:>7.2f} {:>7.2f},{:>7.2f}", s.view, s.light,
                               s.view_dir.theta_deg().value, s.view_dir.phi_deg().value,
                               s.light_dir.theta_deg().value, s.light_dir.phi_deg().value);
            for (double r : s.rmse) out += fmt::format(" {:>14.2f}", psnr_db(e.peak, r));
            out += "\n";
        }
        out += "\n";
    }
    out += fmt::format("{} samples scored, peak {:.4g} (PSNR reference){}\n", e.samples.size(),
                       e.peak, e.baselines ? "" : "; no training images: baselines skipped");
    out += fmt::format("{:<16} {:>14} {:>12} {:>12} {:>10} {:>12}\n", "method", "stored floats",
                       "compression", "RMSE", "PSNR dB", "worst dB");
    for (const MethodSummary& m : e.methods)
        out += fmt::format("{:<16} {:>14} {:>11.1f}x {:>12.4g} {:>10.2f} {:>12.2f}\n", m.name,
                           m.stored_values, m.compression, m.rmse, m.psnr_db, m.worst_psnr_db);
    return out;
}

std::string evaluation_csv(const Evaluation& e) {
    std::string out = "view,light,view_theta_deg,view_phi_deg,light_theta_deg,light_phi_deg";
    for (const MethodSummary& m : e.methods) out += fmt::format(",{0}_rmse,{0}_psnr_db", m.name);
    out += "\n";
    for (const SampleErrors& s : e.samples) {
        out += fmt::format("{},{},{:.6g},{:.6g},{:.6g},{:.6g}", s.view, s.light,
                           s.view_dir.theta_deg().value, s.view_dir.phi_deg().value,
                           s.light_dir.theta_deg().value, s.light_dir.phi_deg().value);
        for (double r : s.rmse) out += fmt::format(",{:.6g},{:.4f}", r, psnr_db(e.peak, r));
        out += "\n";
    }
    return out;
}

}  // namespace btf
