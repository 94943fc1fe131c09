#include "fitting/tucker.h"

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "fitting/block_kernels.h"

namespace btf {

namespace {

// A thread's private Gram sum.
struct GramPart {
    std::vector<double> G;
    GramScratch scratch;
};

// Runs `add(range, G, scratch)` over pixel blocks in parallel and sums the n × n results.
template <class AddBlock>
Eigen::MatrixXd parallel_gram(int n, size_t pixels, size_t block, AddBlock add) {
    tbb::enumerable_thread_specific<GramPart> parts(
        [n] { return GramPart{std::vector<double>(size_t(n) * size_t(n), 0.0), {}}; });
    const std::vector<PixelRange> blocks = pixel_blocks(pixels, block);
    tbb::parallel_for(size_t(0), blocks.size(), [&](size_t b) {
        GramPart& part = parts.local();
        add(blocks[b], part.G.data(), part.scratch);
    });
    std::vector<double> G(size_t(n) * size_t(n), 0.0);
    for (const GramPart& part : parts)
        for (size_t i = 0; i < G.size(); ++i) G[i] += part.G[i];
    symmetrize_upper(G.data(), n);
    // Row-major n × n equals its transpose once symmetric.
    return Eigen::Map<Eigen::MatrixXd>(G.data(), n, n);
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

int choose_rank(int given, const Eigen::VectorXd& values, double energy, int limit,
                const char* mode) {
    if (given < 0 || given > limit)
        throw InputError("--ranks", fmt::format("{} rank {} is outside 1..{}", mode, given, limit));
    return given > 0 ? given : rank_for_energy(values, energy);
}

// D1 = D ×_view Uᵀ (layout [r][l][p]) and its light Gram, in one pass over D.
Eigen::MatrixXd project_views_and_light_gram(const DataTensor& D, const std::vector<float>& UvT,
                                             int rv, std::vector<float>& D1, size_t block) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    D1.resize(size_t(rv) * size_t(L) * P);
    return parallel_gram(L, P, block, [&](PixelRange pr, double* G, GramScratch& scratch) {
        for (int l = 0; l < L; ++l)
            project_rows(UvT.data(), rv, V, D.image(0, l) + pr.begin, D.view_stride(),
                         D1.data() + size_t(l) * P + pr.begin, size_t(L) * P, pr.size());
        for (int r = 0; r < rv; ++r)
            add_gram(D1.data() + size_t(r) * L * P + pr.begin, L, P, pr.size(), G, scratch);
    });
}

// Y = D ×_light Uᵀ (layout [v][s][p]) and its view Gram, in one pass over D (HOOI).
Eigen::MatrixXd project_lights_and_view_gram(const DataTensor& D, const std::vector<float>& UlT,
                                             int rl, std::vector<float>& Y, size_t block) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    Y.resize(size_t(V) * size_t(rl) * P);
    return parallel_gram(V, P, block, [&](PixelRange pr, double* G, GramScratch& scratch) {
        for (int v = 0; v < V; ++v)
            project_rows(UlT.data(), rl, L, D.image(v, 0) + pr.begin, P,
                         Y.data() + size_t(v) * rl * P + pr.begin, P, pr.size());
        for (int s = 0; s < rl; ++s)
            add_gram(Y.data() + size_t(s) * P + pr.begin, V, size_t(rl) * P, pr.size(), G,
                     scratch);
    });
}

Eigen::MatrixXf to_float(const Eigen::MatrixXd& m) { return m.cast<float>(); }

}  // namespace

SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& G) {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> solver(G);
    if (solver.info() != Eigen::Success) throw Error("symmetric eigensolver did not converge");
    const int n = int(G.rows());
    SymmetricEigen e;
    e.values = solver.eigenvalues().reverse();
    e.vectors = solver.eigenvectors().rowwise().reverse();
    for (int c = 0; c < n; ++c) {
        Eigen::Index at;
        e.vectors.col(c).cwiseAbs().maxCoeff(&at);
        if (e.vectors(at, c) < 0) e.vectors.col(c) *= -1.0;
    }
    return e;
}

int rank_for_energy(const Eigen::VectorXd& values, double energy) {
    if (!(energy > 0 && energy <= 1))
        throw InputError("--energy", fmt::format("{} is not in (0, 1]", energy));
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

Eigen::MatrixXd view_gram(const DataTensor& D, size_t block) {
    return parallel_gram(D.views(), D.pixels(), block,
                         [&](PixelRange pr, double* G, GramScratch& scratch) {
                             for (int l = 0; l < D.lights(); ++l)
                                 add_gram(D.image(0, l) + pr.begin, D.views(), D.view_stride(),
                                          pr.size(), G, scratch);
                         });
}

Eigen::MatrixXd light_gram(const DataTensor& D, size_t block) {
    return parallel_gram(D.lights(), D.pixels(), block,
                         [&](PixelRange pr, double* G, GramScratch& scratch) {
                             for (int v = 0; v < D.views(); ++v)
                                 add_gram(D.image(v, 0) + pr.begin, D.lights(),
                                          D.light_stride(), pr.size(), G, scratch);
                         });
}

TuckerModel fit_tucker(const DataTensor& D, const TuckerOptions& options, FitReport* report) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    const size_t block = options.block_pixels;
    const TuckerRanks given = options.ranks.value_or(TuckerRanks{});

    // Mode 1 (view) from D itself.
    const Eigen::MatrixXd Gv = view_gram(D, block);
    SymmetricEigen ev = symmetric_eigen(Gv);
    const int rv = choose_rank(given.view, ev.values, options.energy, V, "view");

    // Mode 2 (light) from D ×_view U_viewᵀ.
    std::vector<float> D1;
    SymmetricEigen el = symmetric_eigen(
        project_views_and_light_gram(D, leading_transposed(ev, rv), rv, D1, block));
    const int rl = choose_rank(given.light, el.values, options.energy, L, "light");
    double discarded = tail_sum(ev.values, rv) + tail_sum(el.values, rl);

    // HOOI: alternately re-solve each of the two small modes with the other one fixed.
    for (int sweep = 0; sweep < options.hooi_sweeps; ++sweep) {
        std::vector<float> Y;
        ev = symmetric_eigen(
            project_lights_and_view_gram(D, leading_transposed(el, rl), rl, Y, block));
        Y = {};
        el = symmetric_eigen(
            project_views_and_light_gram(D, leading_transposed(ev, rv), rv, D1, block));
        // With both modes refined the error is ||D||² minus the retained light energy.
        discarded = std::max(0.0, Gv.trace() - el.values.head(rl).sum());
    }

    TuckerModel model;
    model.views = V;
    model.lights = L;
    model.pixels = P;
    model.U_view = to_float(ev.vectors.leftCols(rv));
    model.U_light = to_float(el.vectors.leftCols(rl));
    model.spectrum_view = ev.values;
    model.spectrum_light = el.values;

    // Mode 3 (pixel): the basis T = D1 ×_light U_lightᵀ, images r·Rl + s.
    const int M = rv * rl;
    model.basis.resize(size_t(M) * P);
    {
        const std::vector<float> UlT = leading_transposed(el, rl);
        const std::vector<PixelRange> blocks = pixel_blocks(P, block);
        tbb::parallel_for(size_t(0), blocks.size(), [&](size_t b) {
            const PixelRange pr = blocks[b];
            for (int r = 0; r < rv; ++r)
                project_rows(UlT.data(), rl, L, D1.data() + size_t(r) * L * P + pr.begin, P,
                             model.basis.data() + size_t(r) * rl * P + pr.begin, P, pr.size());
        });
    }
    D1 = {};

    int rp = given.pixel;
    if (rp < 0) throw InputError("--ranks", fmt::format("pixel rank {} is negative", rp));
    if (rp > 0 && rp < M) {
        // Pixel-mode truncation: the M × M Gram of the basis images, T ≈ Zᵀ U_pixel.
        const Eigen::MatrixXd K = parallel_gram(
            M, P, block, [&](PixelRange pr, double* G, GramScratch& scratch) {
                add_gram(model.basis.data() + pr.begin, M, P, pr.size(), G, scratch);
            });
        const SymmetricEigen ep = symmetric_eigen(K);
        model.spectrum_pixel = ep.values;
        discarded += tail_sum(ep.values, rp);
        std::vector<float> W(size_t(rp) * M);  // Λ^-½ Wᵀ
        model.Z.resize(rp, M);
        for (int q = 0; q < rp; ++q) {
            const double sigma = std::sqrt(std::max(ep.values[q], 0.0));
            for (int k = 0; k < M; ++k) {
                W[size_t(q) * M + k] = sigma > 0 ? float(ep.vectors(k, q) / sigma) : 0.0f;
                model.Z(q, k) = float(ep.vectors(k, q) * sigma);
            }
        }
        model.U_pixel.resize(size_t(rp) * P);
        const std::vector<PixelRange> blocks = pixel_blocks(P, block);
        tbb::parallel_for(size_t(0), blocks.size(), [&](size_t b) {
            const PixelRange pr = blocks[b];
            project_rows(W.data(), rp, M, model.basis.data() + pr.begin, P,
                         model.U_pixel.data() + pr.begin, P, pr.size());
        });
        model.basis = {};
    } else {
        rp = 0;
    }

    if (report) {
        report->ranks = {rv, rl, rp};
        report->data_energy = Gv.trace();
        report->discarded_energy = discarded;
        // Orthonormal factors: ||D − D̂||² = ||D||² − ||core||², and ||core||² is the
        // retained light energy less the discarded pixel energy.
        const double retained = el.values.head(rl).sum() - (rp ? tail_sum(model.spectrum_pixel, rp) : 0);
        report->residual_energy = std::max(0.0, Gv.trace() - retained);
    }
    return model;
}

TuckerModel fit_with_completion(DataTensor& D, const TuckerOptions& options, FitReport* report) {
    const int V = D.views(), L = D.lights();
    const size_t P = D.pixels();
    std::vector<std::pair<int, int>> missing;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if (!D.present(v, l)) missing.emplace_back(v, l);
    if (missing.size() == size_t(V) * size_t(L))
        throw InputError("", "no captured samples to fit");

    // Start from the mean of the captured images sharing the view or the light.
    for (auto [v, l] : missing) {
        std::vector<double> sum(P, 0.0);
        int count = 0;
        auto add = [&](int vv, int ll) {
            const float* img = D.image(vv, ll);
            for (size_t p = 0; p < P; ++p) sum[p] += img[p];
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
        float* out = D.image(v, l);
        for (size_t p = 0; p < P; ++p) out[p] = float(sum[p] / count);
    }

    FitReport fit;
    TuckerModel model = fit_tucker(D, options, &fit);
    int iterations = 1;
    double change = 0;
    std::vector<float> image(P);
    while (!missing.empty()) {
        double diff = 0, norm = 0;
        for (auto [v, l] : missing) {
            model.reconstruct(v, l, image.data());
            float* old = D.image(v, l);
            for (size_t p = 0; p < P; ++p) {
                const double d = double(image[p]) - old[p];
                diff += d * d;
                norm += double(image[p]) * image[p];
                old[p] = image[p];
            }
        }
        change = norm > 0 ? std::sqrt(diff / norm) : std::sqrt(diff);
        if (change < options.completion_tolerance ||
            iterations >= options.completion_max_iterations)
            break;
        model = fit_tucker(D, options, &fit);
        ++iterations;
    }
    if (report) {
        *report = fit;
        report->missing = missing.size();
        report->completion_iterations = missing.empty() ? 0 : iterations;
        report->completion_change = change;
    }
    return model;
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
    if (!pixel_truncated()) {
        combine_rows(c.data(), M, basis.data(), pixels, out, pixels);
        return;
    }
    Eigen::VectorXf cz = Z * Eigen::Map<const Eigen::VectorXf>(c.data(), M);
    combine_rows(cz.data(), pixel_rank(), U_pixel.data(), pixels, out, pixels);
}

void TuckerModel::reconstruct(int view, int light, float* out) const {
    Eigen::VectorXf a = U_view.row(view).transpose(), b = U_light.row(light).transpose();
    synthesize(coefficients(a.data(), b.data()), out);
}

void TuckerModel::basis_image(int k, float* out) const {
    const int M = view_rank() * light_rank();
    std::vector<float> c(size_t(M), 0.0f);
    c[size_t(k)] = 1.0f;
    synthesize(c, out);
}

size_t TuckerModel::stored_values() const {
    size_t n = size_t(U_view.size()) + size_t(U_light.size());
    if (pixel_truncated()) return n + U_pixel.size() + size_t(Z.size());
    return n + basis.size();
}

}  // namespace btf
