#include "fitting/cross_validation.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <string>

#include "core/error.h"
#include "fitting/completion.h"
#include "fitting/tensor_texture.h"

namespace btf {

namespace {

// Each sample's position along its ring (ascending φ) and its ring's size. Rings: samples
// of equal θ (within 1e-5 rad). When no ring has `every` samples, one ring in index order.
struct RingPlace {
    int position = 0, ring_size = 1;
};

std::vector<RingPlace> ring_places(const std::vector<Direction>& d, int every) {
    const int n = int(d.size());
    std::vector<int> order(d.size());
    std::iota(order.begin(), order.end(), 0);
    auto theta = [&](int i) { return d[size_t(i)].theta().value; };
    auto phi = [&](int i) {
        const double p = d[size_t(i)].phi().value;
        return p < 0 ? p + 2 * std::numbers::pi : p;
    };
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return theta(a) < theta(b); });
    std::vector<RingPlace> place(d.size());
    bool any = false;
    for (int begin = 0; begin < n;) {
        int end = begin + 1;
        while (end < n && theta(order[size_t(end)]) - theta(order[size_t(end - 1)]) < 1e-5) ++end;
        std::stable_sort(order.begin() + begin, order.begin() + end,
                         [&](int a, int b) { return phi(a) < phi(b); });
        for (int k = begin; k < end; ++k)
            place[size_t(order[size_t(k)])] = RingPlace{k - begin, end - begin};
        any = any || end - begin >= every;
        begin = end;
    }
    if (!any)
        for (int i = 0; i < n; ++i) place[size_t(i)] = RingPlace{i, n};
    return place;
}

// D at every step-th texel in x and y, its missing samples filled by the neighbours'
// interpolation (the pixel mean where none is known); presence flags kept.
DataTensor subsampled(const DataTensor& D, const std::vector<Direction>& views,
                      const std::vector<Direction>& lights, int step) {
    const int V = D.views(), L = D.lights(), C = D.channels();
    const int w = (D.width() + step - 1) / step, h = (D.height() + step - 1) / step;
    DataTensor R(V, L, w, h, C);
    std::vector<float> full(D.pixels()), small(R.pixels());
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) {
            D.get_image(v, l, full.data());
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < C; ++c)
                        small[(size_t(y) * size_t(w) + size_t(x)) * size_t(C) + size_t(c)] =
                            full[(size_t(y * step) * size_t(D.width()) + size_t(x * step)) *
                                     size_t(C) +
                                 size_t(c)];
            R.set_image(v, l, small.data());
            R.set_present(v, l, D.present(v, l));
        }
    if (R.missing_count() == 0) return R;
    std::vector<char> known(size_t(V) * size_t(L));
    std::vector<std::pair<int, int>> present;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if ((known[size_t(v) * size_t(L) + size_t(l)] = R.present(v, l) ? 1 : 0))
                present.emplace_back(v, l);
    if (present.empty()) throw InputError("", "no captured samples to cross-validate");
    std::vector<float> mean(R.pixels());
    pixel_mean_fill(R, present, mean.data());
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if (!R.present(v, l)) {
                if (!neighbour_fill(R, views, lights, known, v, l, small.data())) small = mean;
                R.set_image(v, l, small.data());
            }
    return R;
}

std::vector<Direction> pick(const std::vector<Direction>& d, const std::vector<int>& idx) {
    std::vector<Direction> out;
    for (int i : idx) out.push_back(d[size_t(i)]);
    return out;
}

// Factor rows at every direction: the training rows where trained, interpolated elsewhere.
Eigen::MatrixXf rows_at(const Eigen::MatrixXf& U, const std::vector<int>& train,
                        const std::vector<Direction>& all, const DirectionInterpolator& interp) {
    Eigen::MatrixXf out = Eigen::MatrixXf::Zero(Eigen::Index(all.size()), U.cols());
    std::vector<int> slot(all.size(), -1);
    for (size_t j = 0; j < train.size(); ++j) slot[size_t(train[j])] = int(j);
    for (size_t i = 0; i < all.size(); ++i) {
        if (slot[i] >= 0) {
            out.row(Eigen::Index(i)) = U.row(slot[i]);
            continue;
        }
        const InterpolationWeights w = interp.weights(all[i]);
        for (int k = 0; k < w.count; ++k)
            out.row(Eigen::Index(i)) += float(w.weight[size_t(k)]) * U.row(w.index[size_t(k)]);
    }
    return out;
}

}  // namespace

double ttex_half_bytes(int views, int lights, size_t pixels, const TuckerRanks& ranks) {
    const double header = 8 + 4 + 4 + 3 * 4 + 4 + 3 + 5 * 4;
    const double directions = 16.0 * (views + lights);
    const double factors = 4.0 * (double(views) * ranks.view + double(lights) * ranks.light);
    const double M = double(ranks.view) * ranks.light;
    // Pixel-truncated: half-float U_pixel, float Z and the pixel spectrum (M values).
    const bool truncated = ranks.pixel > 0 && ranks.pixel < M;
    const double basis = truncated ? ranks.pixel * (2.0 * double(pixels) + 4.0 * M) + 8.0 * M
                                   : 2.0 * M * double(pixels);
    const double spectra = 3 * 4 + 8.0 * (views + lights);
    const double statistics = 6 * 8 + 8 + 4 + 8 + 4 + 8;
    return header + directions + factors + basis + spectra + statistics;
}

std::vector<TuckerRanks> default_rank_grid(int views, int lights) {
    std::vector<TuckerRanks> grid;
    for (double f : {0.25, 0.35, 0.5, 0.7, 1.0}) {
        const TuckerRanks r{std::max(1, int(std::lround(f * views))),
                            std::max(1, int(std::lround(f * lights))), 0};
        if (grid.empty() || grid.back().view != r.view || grid.back().light != r.light)
            grid.push_back(r);
    }
    return grid;
}

std::vector<TuckerRanks> pixel_rank_grid(const std::vector<TuckerRanks>& grid, int views,
                                         int lights, size_t pixels) {
    std::vector<TuckerRanks> out = grid;
    const double whole = ttex_half_bytes(views, lights, pixels, {views, lights, 0});
    for (int rp = 16; 2 * rp <= views * lights; rp *= 2) {
        const TuckerRanks r{views, lights, rp};
        if (2 * ttex_half_bytes(views, lights, pixels, r) > whole) break;
        out.push_back(r);
    }
    return out;
}

std::vector<TuckerRanks> default_candidates(const DataTensor& D) {
    return pixel_rank_grid(default_rank_grid(D.views(), D.lights()), D.views(), D.lights(),
                           D.pixels());
}

CrossValidation cross_validate(const DataTensor& D, const std::vector<Direction>& views,
                               const std::vector<Direction>& lights,
                               const CrossValidationOptions& options) {
    const int V = D.views(), L = D.lights();
    if (int(views.size()) != V || int(lights.size()) != L)
        throw Error("cross-validation: directions do not match the tensor");
    if (options.every < 2) throw InputError("--folds", fmt::format("{} is below 2", options.every));
    if (options.texel_step < 0)
        throw InputError("texel step", fmt::format("{} is negative", options.texel_step));
    const std::vector<TuckerRanks> candidates =
        options.candidates.empty() ? default_candidates(D) : options.candidates;
    for (const TuckerRanks& r : candidates) check_ranks(r, V, L);
    const int folds = options.folds > 0 ? std::min(options.folds, options.every) : options.every;

    CrossValidation cv;
    cv.peak = D.max_abs(true);
    cv.texel_step = options.texel_step > 0
                        ? options.texel_step
                        : std::max(1, (std::max(D.width(), D.height()) + 63) / 64);
    const DataTensor R = subsampled(D, views, lights, cv.texel_step);
    const size_t P = R.pixels();
    const std::vector<RingPlace> view_place = ring_places(views, options.every),
                                 light_place = ring_places(lights, options.every);
    std::vector<double> residual(candidates.size(), 0.0), fit_residual(candidates.size(), 0.0);
    double values = 0, fit_values = 0;
    std::vector<float> image(P);

    for (int fold = 0; fold < folds; ++fold) {
        std::vector<int> train_v, train_l;
        std::vector<char> held_v(views.size()), held_l(lights.size());
        for (int v = 0; v < V; ++v) {
            const RingPlace& p = view_place[size_t(v)];
            held_v[size_t(v)] = p.ring_size >= options.every && p.position % options.every == fold;
            if (!held_v[size_t(v)]) train_v.push_back(v);
        }
        for (int l = 0; l < L; ++l) {
            const RingPlace& p = light_place[size_t(l)];
            held_l[size_t(l)] = p.ring_size >= options.every && p.position % options.every == fold;
            if (!held_l[size_t(l)]) train_l.push_back(l);
        }
        if (int(train_v.size()) == V && int(train_l.size()) == L) continue;
        ++cv.folds;
        DataTensor T(int(train_v.size()), int(train_l.size()), R.width(), R.height(), R.channels());
        for (size_t i = 0; i < train_v.size(); ++i)
            for (size_t j = 0; j < train_l.size(); ++j) {
                R.get_image(train_v[i], train_l[j], image.data());
                T.set_image(int(i), int(j), image.data());
            }
        const DirectionInterpolator view_interp(pick(views, train_v), options.interpolation),
            light_interp(pick(lights, train_l), options.interpolation);
        // The held-out pairs' truth, for scoring: (v, l) with v or l held out, present.
        std::vector<std::pair<int, int>> scored;
        for (int v = 0; v < V; ++v)
            for (int l = 0; l < L; ++l)
                if ((held_v[size_t(v)] || held_l[size_t(l)]) && D.present(v, l))
                    scored.emplace_back(v, l);
        cv.held_out_pairs += scored.size();
        values += double(scored.size()) * double(P);
        fit_values += double(train_v.size()) * double(train_l.size()) * double(P);

        for (size_t c = 0; c < candidates.size(); ++c) {
            check_cancel(options.fit.cancel, "cross-validation");
            TuckerOptions o = options.fit;
            const int rv = std::min(candidates[c].view, int(train_v.size())),
                      rl = std::min(candidates[c].light, int(train_l.size()));
            // A pixel rank at or beyond the fold's basis keeps it whole.
            const int rp = candidates[c].pixel < rv * rl ? candidates[c].pixel : 0;
            o.ranks = TuckerRanks{rv, rl, rp};
            o.on_completion_step = nullptr;
            FitReport report;
            const TuckerModel m = fit_tucker(T, o, &report);
            fit_residual[c] += report.residual_energy;
            const int Rv = m.view_rank(), Rl = m.light_rank();
            const Eigen::MatrixXf A = rows_at(m.U_view, train_v, views, view_interp),
                                  B = rows_at(m.U_light, train_l, lights, light_interp);
            Eigen::MatrixXf truncated;  // the basis rebuilt from U_pixel and Z
            if (m.pixel_truncated())
                truncated = Eigen::Map<const Eigen::MatrixXf>(m.U_pixel.data(), Eigen::Index(P),
                                                              m.pixel_rank()) *
                            m.Z;
            const Eigen::Map<const Eigen::MatrixXf> basis(
                m.pixel_truncated() ? truncated.data() : m.basis.data(), Eigen::Index(P),
                Eigen::Index(Rv) * Rl);
            // Per light: M (P × Rv), column r = sum_s B(l, s) basis(r·Rl + s); then all
            // views at once, M Aᵀ (P × V).
            std::vector<std::vector<std::pair<int, int>>> by_light(lights.size());
            for (auto [v, l] : scored) by_light[size_t(l)].emplace_back(v, l);
            double e = 0;
            Eigen::MatrixXf M(Eigen::Index(P), Rv);
            for (int l = 0; l < L; ++l) {
                if (by_light[size_t(l)].empty()) continue;
                const Eigen::VectorXf b = B.row(l).transpose();
                for (int r = 0; r < Rv; ++r)
                    M.col(r) = basis.middleCols(Eigen::Index(r) * Rl, Rl) * b;
                const Eigen::MatrixXf pred = M * A.transpose();
                for (auto [v, ll] : by_light[size_t(l)]) {
                    R.get_image(v, ll, image.data());
                    for (size_t p = 0; p < P; ++p) {
                        const double d = double(pred(Eigen::Index(p), v)) - image[p];
                        e += d * d;
                    }
                }
            }
            residual[c] += e;
            if (options.on_candidate && fold == folds - 1)
                options.on_candidate(c, candidates.size());
        }
    }
    if (cv.folds == 0 || values == 0)
        throw InputError("--folds",
                         fmt::format("holding out every {}th sample of each ring leaves nothing "
                                     "out of {} views and {} lights",
                                     options.every, V, L));
    for (size_t c = 0; c < candidates.size(); ++c) {
        CrossValidationRow row;
        row.ranks = candidates[c];
        row.rmse = std::sqrt(residual[c] / values);
        row.psnr_db = psnr_db(cv.peak, row.rmse);
        row.fit_rmse = std::sqrt(fit_residual[c] / fit_values);
        // The interpolation's share of the held-out error, taken to the full sampling's
        // spacing (half the held-out one): divided by 2^order in mean square.
        const double fit_ms = row.fit_rmse * row.fit_rmse, held_ms = row.rmse * row.rmse;
        row.spacing_corrected_rmse =
            std::sqrt(std::min(held_ms, fit_ms) +
                      std::max(0.0, held_ms - fit_ms) / std::pow(2.0, options.spacing_order));
        row.spacing_corrected_psnr_db = psnr_db(cv.peak, row.spacing_corrected_rmse);
        row.storage_bytes = ttex_half_bytes(V, L, D.pixels(), candidates[c]);
        cv.rows.push_back(row);
    }
    return cv;
}

std::string rank_text(const TuckerRanks& r) {
    return r.pixel > 0 ? fmt::format("({}, {}, {})", r.view, r.light, r.pixel)
                       : fmt::format("({}, {})", r.view, r.light);
}

std::string format_cross_validation(const CrossValidation& cv, size_t chosen) {
    std::string out = fmt::format(
        "cross-validation: {} held-out pairs over {} fold{}, {}\n"
        "  ranks             .ttex bytes   held-out RMSE   held-out PSNR   at full spacing\n",
        cv.held_out_pairs, cv.folds, cv.folds == 1 ? "" : "s",
        cv.texel_step == 1 ? std::string("all texels")
                           : fmt::format("every {}th texel in x and y", cv.texel_step));
    for (size_t i = 0; i < cv.rows.size(); ++i) {
        const CrossValidationRow& r = cv.rows[i];
        out += fmt::format("{} {:<17} {:>11.0f}   {:>13.4g}   {:>10.2f} dB   {:>12.2f} dB\n",
                           i == chosen ? "*" : " ", rank_text(r.ranks), r.storage_bytes, r.rmse,
                           r.psnr_db, r.spacing_corrected_psnr_db);
    }
    return out;
}

size_t choose_by_margin(const CrossValidation& cv, double margin_db) {
    if (cv.rows.empty()) throw Error("cross-validation: no candidates");
    double best = -std::numeric_limits<double>::infinity();
    for (const CrossValidationRow& r : cv.rows) best = std::max(best, r.spacing_corrected_psnr_db);
    size_t chosen = cv.rows.size();
    for (size_t i = 0; i < cv.rows.size(); ++i) {
        const CrossValidationRow& r = cv.rows[i];
        if (r.spacing_corrected_psnr_db < best - margin_db) continue;
        if (chosen == cv.rows.size() || r.storage_bytes < cv.rows[chosen].storage_bytes ||
            (r.storage_bytes == cv.rows[chosen].storage_bytes &&
             r.spacing_corrected_psnr_db > cv.rows[chosen].spacing_corrected_psnr_db))
            chosen = i;
    }
    return chosen;
}

}  // namespace btf
