#include "fitting/tucker.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"
#include "fitting/block_kernels.h"

namespace btf {

namespace {

// A thread's private Gram sum and scratch.
struct Work {
    std::vector<double> G;
    std::vector<float> block;  // a projected block (D ×_mode Uᵀ restricted to the block)
    KernelScratch scratch;
};

// The memory after view v's panel of block b (all its lights' runs): the next view's panel,
// or the next block's first one. A sweep over the views of consecutive blocks reads D in
// memory order, and each kernel call prefetches what the next will read.
PrefetchRange next_view_panel(const DataTensor& D, size_t b, int v) {
    const size_t panel = size_t(D.lights()) * D.run_stride();
    const float* next = D.run(b, v, 0) + panel;
    const float* end = D.block_data(0) + D.stored_floats();
    return {next, next < end ? std::min(panel, size_t(end - next)) : 0};
}

// Runs f(i) for items [0, count) in parallel, each task on consecutive items in order (so
// that a kernel's next-panel prefetch lands in what the same task reads next).
template <class F>
void parallel_in_order(size_t count, F f) {
    tbb::parallel_for(tbb::blocked_range<size_t>(0, count),
                      [&](const tbb::blocked_range<size_t>& r) {
                          for (size_t i = r.begin(); i != r.end(); ++i) f(i);
                      });
}

// Runs `add(item, work)` for items [0, count) in parallel and sums the n × n Grams.
template <class AddItem>
Eigen::MatrixXd parallel_gram(int n, size_t count, AddItem add) {
    tbb::enumerable_thread_specific<Work> works([n] {
        return Work{std::vector<double>(size_t(n) * size_t(n), 0.0), {}, {}};
    });
    parallel_in_order(count, [&](size_t i) { add(i, works.local()); });
    std::vector<double> G(size_t(n) * size_t(n), 0.0);
    for (const Work& w : works)
        for (size_t i = 0; i < G.size(); ++i) G[i] += w.G[i];
    symmetrize_upper(G.data(), n);
    return Eigen::Map<Eigen::MatrixXd>(G.data(), n, n);  // symmetric: layout does not matter
}

// The transpose of the leading `rank` eigenvectors, row-major rank × n, as float.
std::vector<float> leading_transposed(const SymmetricEigen& e, int rank) {
    const int n = int(e.vectors.rows());
    std::vector<float> M(size_t(rank) * size_t(n));
    for (int r = 0; r < rank; ++r)
        for (int i = 0; i < n; ++i) M[size_t(r) * n + i] = float(e.vectors(i, r));
    return M;
}

double tail_sum(const Eigen::VectorXd& values, int from) {
    double s = 0;
    for (int i = from; i < values.size(); ++i) s += std::max(values[i], 0.0);
    return s;
}

int choose_rank(int given, const Eigen::VectorXd& values, double energy) {
    return given > 0 ? given : rank_for_energy(values, energy);
}

// Block b of D ×_view Uᵀ into w.block: row (r, l) at (r·L + l)·stride.
void project_views(const DataTensor& D, size_t b, const std::vector<float>& UvT, int rv, Work& w) {
    const int V = D.views(), L = D.lights();
    const size_t S = D.run_stride(), len = D.block_range(b).size();
    w.block.resize(size_t(rv) * L * S);
    for (int l = 0; l < L; ++l)
        project_rows(UvT.data(), rv, V, D.run(b, 0, l), D.view_row_stride(),
                     w.block.data() + size_t(l) * S, size_t(L) * S, len, w.scratch);
}

// Light Gram of D ×_view Uᵀ, one pass over D; the projection lives one block at a time.
Eigen::MatrixXd light_gram_after_views(const DataTensor& D, const std::vector<float>& UvT, int rv) {
    const int L = D.lights();
    const size_t S = D.run_stride();
    return parallel_gram(L, D.block_count(), [&](size_t b, Work& w) {
        project_views(D, b, UvT, rv, w);
        const size_t len = D.block_range(b).size();
        for (int r = 0; r < rv; ++r)
            add_gram(w.block.data() + size_t(r) * L * S, L, S, len, w.G.data(), w.scratch);
    });
}

// Block b of D ×_light Uᵀ into w.block: row (s, v) at (s·V + v)·stride.
void project_lights(const DataTensor& D, size_t b, const std::vector<float>& UlT, int rl, Work& w) {
    const int V = D.views(), L = D.lights();
    const size_t S = D.run_stride(), len = D.block_range(b).size();
    w.block.resize(size_t(rl) * V * S);
    for (int v = 0; v < V; ++v)
        project_rows(UlT.data(), rl, L, D.run(b, v, 0), D.light_row_stride(),
                     w.block.data() + size_t(v) * S, size_t(V) * S, len, w.scratch,
                     best_kernel_isa(), next_view_panel(D, b, v));
}

// View Gram of D ×_light Uᵀ (HOOI), one pass over D.
Eigen::MatrixXd view_gram_after_lights(const DataTensor& D, const std::vector<float>& UlT, int rl) {
    const int V = D.views();
    const size_t S = D.run_stride();
    return parallel_gram(V, D.block_count(), [&](size_t b, Work& w) {
        const size_t len = D.block_range(b).size();
        project_lights(D, b, UlT, rl, w);
        for (int s = 0; s < rl; ++s)
            add_gram(w.block.data() + size_t(s) * V * S, V, S, len, w.G.data(), w.scratch);
    });
}

}  // namespace

SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& G) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(G);
    if (solver.info() != Eigen::Success) throw Error("symmetric eigensolver did not converge");
    SymmetricEigen e;
    e.values = solver.eigenvalues().reverse();
    e.vectors = solver.eigenvectors().rowwise().reverse();
    for (Eigen::Index c = 0; c < e.vectors.cols(); ++c) {
        Eigen::Index at;
        e.vectors.col(c).cwiseAbs().maxCoeff(&at);
        if (e.vectors(at, c) < 0) e.vectors.col(c) *= -1.0;
    }
    return e;
}

GramFactors gram_factors(const SymmetricEigen& e, int k) {
    const int n = int(e.vectors.rows());
    GramFactors f;
    f.whiten.resize(size_t(k) * n);
    f.coefficients.resize(k, n);
    for (int q = 0; q < k; ++q) {
        const double sigma = std::sqrt(std::max(e.values[q], 0.0));
        for (int j = 0; j < n; ++j) {
            f.whiten[size_t(q) * n + j] = sigma > 0 ? float(e.vectors(j, q) / sigma) : 0.0f;
            f.coefficients(q, j) = float(e.vectors(j, q) * sigma);
        }
    }
    return f;
}

int rank_for_energy(const Eigen::VectorXd& values, double energy) {
    if (!(energy > 0 && energy <= 1))
        throw InputError("", fmt::format("energy {} is not in (0, 1]", energy));
    double total = 0;
    for (double v : values) total += std::max(v, 0.0);
    if (total <= 0) return 1;
    double kept = 0;
    for (int r = 0; r < values.size(); ++r) {
        kept += std::max(values[r], 0.0);
        if (kept >= energy * total * (1 - 1e-12)) return r + 1;
    }
    return int(values.size());
}

Eigen::MatrixXd view_gram(const DataTensor& D) {
    return parallel_gram(D.views(), D.block_count(), [&](size_t b, Work& w) {
        const size_t len = D.block_range(b).size();
        for (int l = 0; l < D.lights(); ++l)
            add_gram(D.run(b, 0, l), D.views(), D.view_row_stride(), len, w.G.data(), w.scratch);
    });
}

Eigen::MatrixXd light_gram(const DataTensor& D) {
    return parallel_gram(D.lights(), D.block_count(), [&](size_t b, Work& w) {
        const size_t len = D.block_range(b).size();
        for (int v = 0; v < D.views(); ++v)
            add_gram(D.run(b, v, 0), D.lights(), D.light_row_stride(), len, w.G.data(), w.scratch,
                     best_kernel_isa(), next_view_panel(D, b, v));
    });
}

void check_ranks(const TuckerRanks& ranks, int views, int lights) {
    const std::string where =
        ranks.pixel ? fmt::format("ranks ({}, {}, {})", ranks.view, ranks.light, ranks.pixel)
                    : fmt::format("ranks ({}, {})", ranks.view, ranks.light);
    const auto fail = [&](const char* mode, int rank, const std::string& why) {
        throw InputError(where, fmt::format("{} rank {} {}", mode, rank, why));
    };
    // 0 leaves a mode to the energy rule (the pixel mode: untruncated).
    if (ranks.view < 0) fail("view", ranks.view, "is negative");
    if (ranks.light < 0) fail("light", ranks.light, "is negative");
    if (ranks.pixel < 0) fail("pixel", ranks.pixel, "is negative");
    if (ranks.view > views) fail("view", ranks.view, fmt::format("exceeds the {} views", views));
    if (ranks.light > lights)
        fail("light", ranks.light, fmt::format("exceeds the {} lights", lights));
}

double st_hosvd_cost(int views, int lights, int view_rank, int light_rank, ModeOrder order) {
    const double V = views, L = lights, rv = view_rank, rl = light_rank;
    // Symmetric Grams count n(n+1)/2 products per pair of rows.
    const double basis = std::min(rl * L * V + rv * V * rl, rv * V * L + rl * L * rv);
    if (order == ModeOrder::ViewFirst)
        return V * (V + 1) / 2 * L + (rv * V * L + L * (L + 1) / 2 * rv) + basis;
    return L * (L + 1) / 2 * V + (rl * L * V + V * (V + 1) / 2 * rl) + basis;
}

ModeOrder cheapest_mode_order(int views, int lights, const std::optional<TuckerRanks>& ranks) {
    // Ranks chosen by energy are not known yet: cost the worst case, full ranks.
    const int rv = ranks && ranks->view > 0 ? ranks->view : views;
    const int rl = ranks && ranks->light > 0 ? ranks->light : lights;
    return st_hosvd_cost(views, lights, rv, rl, ModeOrder::LightFirst) <
                   st_hosvd_cost(views, lights, rv, rl, ModeOrder::ViewFirst)
               ? ModeOrder::LightFirst
               : ModeOrder::ViewFirst;
}

TuckerModel fit_tucker(const DataTensor& D, const TuckerOptions& options, FitReport* report,
                       FloatBuffer recycled) {
    MemorySource source(D);
    return fit_tucker(source, options, report, std::move(recycled));
}

TuckerModel fit_tucker(TensorSource& source, const TuckerOptions& options, FitReport* report,
                       FloatBuffer recycled) {
    const int V = source.views(), L = source.lights();
    const size_t P = source.pixels();
    const TuckerRanks given = options.ranks.value_or(TuckerRanks{});
    if (options.ranks) check_ranks(*options.ranks, V, L);
    const ModeOrder order = options.mode_order.value_or(cheapest_mode_order(V, L, options.ranks));
    const bool light_first = order == ModeOrder::LightFirst;

    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    const auto lap = [&t0] {
        const auto now = Clock::now();
        const double s = std::chrono::duration<double>(now - t0).count();
        t0 = now;
        return s;
    };
    double times[4] = {0, 0, 0, 0};

    // The two small modes, in the order of truncation. Each mode's Gram: of D itself (no
    // factor for the other mode yet), or of D ×_other Uᵀ; one read of D either way.
    struct Mode {
        int given;
        SymmetricEigen e;
        int rank = 0;
    };
    Mode view{given.view, {}}, light{given.light, {}};
    Mode& first = light_first ? light : view;
    Mode& second = light_first ? view : light;
    const auto gram = [&](const Mode& m, const Mode* other) -> Eigen::MatrixXd {
        const bool is_view = &m == &view;
        const std::vector<float> UT =
            other ? leading_transposed(other->e, other->rank) : std::vector<float>();
        const auto slab_gram = [&](const DataTensor& D) {
            if (!other) return is_view ? view_gram(D) : light_gram(D);
            return is_view ? view_gram_after_lights(D, UT, other->rank)
                           : light_gram_after_views(D, UT, other->rank);
        };
        // One read of the tensor, slab by slab (one slab when it is in memory).
        Eigen::MatrixXd G = Eigen::MatrixXd::Zero(is_view ? V : L, is_view ? V : L);
        source.for_each_slab(is_view ? "view Gram" : "light Gram",
                             [&](const DataTensor& D, size_t) { G += slab_gram(D); });
        source.sum(G);
        return G;
    };
    const auto solve = [&](Mode& m, const Mode* other) {
        check_cancel(options.cancel, "fit");
        m.e = symmetric_eigen(gram(m, other));
        m.rank = choose_rank(m.given, m.e.values, options.energy);
    };

    // The first mode's Gram, from D: its trace is ||D||².
    solve(first, nullptr);
    const double data_energy = first.e.values.sum();
    times[0] = lap();
    solve(second, &first);
    double discarded =
        tail_sum(first.e.values, first.rank) + tail_sum(second.e.values, second.rank);
    // HOOI: re-solve each small mode with the other one fixed (two reads per sweep).
    for (int sweep = 0; sweep < options.hooi_sweeps; ++sweep) {
        solve(first, &second);
        solve(second, &first);
        // Both modes refined: the error is ||D||² less the energy the last factor keeps.
        discarded = std::max(0.0, data_energy - second.e.values.head(second.rank).sum());
    }
    times[1] = lap();
    const SymmetricEigen &ev = view.e, &el = light.e;
    const int rv = view.rank, rl = light.rank;

    TuckerModel model;
    model.views = V;
    model.lights = L;
    model.pixels = P;
    model.U_view = ev.vectors.leftCols(rv).cast<float>();
    model.U_light = el.vectors.leftCols(rl).cast<float>();
    model.spectrum_view = ev.values;
    model.spectrum_light = el.values;

    // Mode 3 (pixel): the basis T = D ×_light U_lightᵀ ×_view U_viewᵀ, image r·Rl + s:
    // one more read (recomputing a projection block by block beats storing one), lights
    // first as that order costs fewer multiplications (Rl·L·V + Rv·V·Rl per pixel).
    const int M = rv * rl;
    check_cancel(options.cancel, "fit");
    model.basis = recycled.size() == size_t(M) * P
                      ? std::move(recycled)
                      : FloatBuffer(size_t(M) * P, FloatBuffer::uninitialized);
    {
        const std::vector<float> UvT = leading_transposed(ev, rv), UlT = leading_transposed(el, rl);
        tbb::enumerable_thread_specific<Work> works;
        source.for_each_slab("basis", [&](const DataTensor& D, size_t p0) {
            const size_t S = D.run_stride();
            parallel_in_order(D.block_count(), [&](size_t b) {
                Work& w = works.local();
                project_lights(D, b, UlT, rl, w);
                const PixelRange pr = D.block_range(b);
                for (int s = 0; s < rl; ++s)
                    project_rows(UvT.data(), rv, V, w.block.data() + size_t(s) * V * S, S,
                                 model.basis.data() + size_t(s) * P + p0 + pr.begin, size_t(rl) * P,
                                 pr.size(), w.scratch);
            });
        });
        source.gather(model.basis.data(), size_t(M));
    }

    times[2] = lap();

    int rp = given.pixel;
    if (rp > 0 && rp < M) {
        check_cancel(options.cancel, "fit");
        // Pixel-mode truncation: eigen-decompose the M × M Gram of the basis images,
        // K = W Λ Wᵀ; U_pixel = Λ^-½ Wᵀ T (orthonormal), Z = Λ^½ Wᵀ, so T ≈ Zᵀ U_pixel.
        const std::vector<PixelRange> ranges = pixel_blocks(P, DataTensor::kDefaultBlock);
        const Eigen::MatrixXd K = parallel_gram(M, ranges.size(), [&](size_t i, Work& w) {
            add_gram(model.basis.data() + ranges[i].begin, M, P, ranges[i].size(), w.G.data(),
                     w.scratch);
        });
        const SymmetricEigen ep = symmetric_eigen(K);
        model.spectrum_pixel = ep.values;
        discarded += tail_sum(ep.values, rp);
        GramFactors f = gram_factors(ep, rp);
        const std::vector<float>& W = f.whiten;
        model.Z = std::move(f.coefficients);
        model.U_pixel = FloatBuffer(size_t(rp) * P, FloatBuffer::uninitialized);
        tbb::enumerable_thread_specific<KernelScratch> scratch;
        tbb::parallel_for(size_t(0), ranges.size(), [&](size_t i) {
            project_rows(W.data(), rp, M, model.basis.data() + ranges[i].begin, P,
                         model.U_pixel.data() + ranges[i].begin, P, ranges[i].size(),
                         scratch.local());
        });
        model.basis = FloatBuffer();
    } else {
        rp = 0;
    }
    times[3] = lap();

    if (report) {
        report->ranks = {rv, rl, rp};
        report->data_energy = data_energy;
        report->order = order;
        report->discarded_energy = discarded;
        // Orthonormal factors: ||D − D̂||² = ||D||² − ||core||², where ||core||² is the
        // energy the light factor keeps less what the pixel truncation drops.
        const double kept = second.e.values.head(second.rank).sum() -
                            (rp ? tail_sum(model.spectrum_pixel, rp) : 0.0);
        report->residual_energy = std::max(0.0, data_energy - kept);
        report->seconds_first_mode = times[0];
        report->seconds_second_mode = times[1];
        report->seconds_basis = times[2];
        report->seconds_pixel = times[3];
    }
    return model;
}

AlternatingCompletion alternate_fit_and_refill(
    const std::vector<std::pair<int, int>>& missing, size_t pixels, const TuckerOptions& options,
    const std::function<TuckerModel(FloatBuffer, FitReport*)>& fit,
    const std::function<double(int, int, const std::vector<float>&)>& refill) {
    AlternatingCompletion a;
    a.model = fit(FloatBuffer(), &a.fit);
    a.iterations = 1;
    std::vector<float> image(pixels);
    while (!missing.empty()) {
        double diff = 0, norm = 0;
        for (auto [v, l] : missing) {
            a.model.reconstruct(v, l, image.data());
            for (float x : image) norm += double(x) * x;
            diff += refill(v, l, image);
        }
        a.change = norm > 0 ? std::sqrt(diff / norm) : std::sqrt(diff);
        if (options.on_completion_step) options.on_completion_step(a.iterations, a.change);
        if (a.change < options.completion_tolerance ||
            a.iterations >= options.completion_max_iterations)
            break;
        check_cancel(options.cancel, "fit");
        a.model = fit(std::move(a.model.basis), &a.fit);
        ++a.iterations;
    }
    return a;
}

TuckerModel fit_with_completion(DataTensor& D, const TuckerOptions& options, FitReport* report) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    std::vector<std::pair<int, int>> missing;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if (!D.present(v, l)) missing.emplace_back(v, l);
    if (missing.size() == size_t(V) * size_t(L)) throw InputError("", "no captured samples to fit");

    // Start from the mean of the captured images sharing the view or the light (of all
    // captured images if there are none).
    std::vector<float> image(P);
    for (auto [v, l] : missing) {
        std::vector<double> sum(P, 0.0);
        int count = 0;
        auto add = [&](int vv, int ll) {
            D.get_image(vv, ll, image.data());
            for (size_t p = 0; p < P; ++p) sum[p] += image[p];
            ++count;
        };
        for (int ll = 0; ll < L; ++ll)
            if (D.present(v, ll)) add(v, ll);
        for (int vv = 0; vv < V; ++vv)
            if (D.present(vv, l)) add(vv, l);
        if (count == 0)
            for (int vv = 0; vv < V; ++vv)
                for (int ll = 0; ll < L; ++ll)
                    if (D.present(vv, ll)) add(vv, ll);
        for (size_t p = 0; p < P; ++p) image[p] = float(sum[p] / count);
        D.set_image(v, l, image.data());
    }

    std::vector<float> old(P);
    AlternatingCompletion done = alternate_fit_and_refill(
        missing, P, options,
        [&](FloatBuffer recycled, FitReport* fit) {
            return fit_tucker(D, options, fit, std::move(recycled));
        },
        [&](int v, int l, const std::vector<float>& filled) {
            D.get_image(v, l, old.data());
            double diff = 0;
            for (size_t p = 0; p < P; ++p) {
                const double d = double(filled[p]) - old[p];
                diff += d * d;
            }
            D.set_image(v, l, filled.data());
            return diff;
        });
    if (report) {
        *report = done.fit;
        report->missing = missing.size();
        report->completion_iterations = missing.empty() ? 0 : done.iterations;
        report->completion_change = done.change;
    }
    return std::move(done.model);
}

std::vector<float> TuckerModel::coefficients(const float* a, const float* b) const {
    const int rv = view_rank(), rl = light_rank();
    std::vector<float> c(size_t(rv) * rl);
    for (int r = 0; r < rv; ++r)
        for (int s = 0; s < rl; ++s) c[size_t(r) * rl + s] = a[r] * b[s];
    return c;
}

void TuckerModel::synthesize(const std::vector<float>& c, float* out) const {
    const int M = view_rank() * light_rank();
    if (int(c.size()) != M) throw Error("synthesize: coefficient count does not match the ranks");
    if (!pixel_truncated()) return combine_rows(c.data(), M, basis.data(), pixels, out, pixels);
    const Eigen::VectorXf cz = Z * Eigen::Map<const Eigen::VectorXf>(c.data(), M);
    combine_rows(cz.data(), pixel_rank(), U_pixel.data(), pixels, out, pixels);
}

void TuckerModel::reconstruct(int view, int light, float* out) const {
    const Eigen::VectorXf a = U_view.row(view).transpose(), b = U_light.row(light).transpose();
    synthesize(coefficients(a.data(), b.data()), out);
}

void TuckerModel::basis_image(int k, float* out) const {
    std::vector<float> c(size_t(view_rank() * light_rank()), 0.0f);
    c[size_t(k)] = 1.0f;
    synthesize(c, out);
}

size_t TuckerModel::stored_values() const {
    const size_t n = size_t(U_view.size()) + size_t(U_light.size());
    if (pixel_truncated()) return n + U_pixel.size() + size_t(Z.size());
    return n + basis.size();
}

}  // namespace btf
