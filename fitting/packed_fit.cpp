#include "fitting/packed_fit.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "core/error.h"
#include "fitting/completion.h"

namespace btf {

size_t in_memory_tensor_bytes(int views, int lights, size_t pixels, size_t block) {
    const size_t blocks = (pixels + block - 1) / block;
    return blocks * size_t(views) * size_t(lights) * ((block + 15) / 16 * 16 + 16) * sizeof(float);
}

size_t default_memory_budget() {
    const size_t physical = physical_memory();
    return physical > 0 ? physical / 2 : size_t(4) << 30;
}

namespace {

// The starting fill of each missing sample: the mean of the captured images sharing its view
// or its light (of all captured images if there are none), in one pass over the store.
void start_fills(PackedSource& src, const std::vector<std::pair<int, int>>& missing) {
    const int V = src.views(), L = src.lights();
    const size_t P = src.pixels();
    std::vector<std::vector<float>> fills(missing.size(), std::vector<float>(P, 0.0f));
    src.for_each_slab("completion start", [&](const DataTensor& D, size_t p0) {
        tbb::parallel_for(size_t(0), missing.size() * D.block_count(), [&](size_t task) {
            const auto [v, l] = missing[task / D.block_count()];
            const size_t b = task % D.block_count();
            const PixelRange r = D.block_range(b);
            std::vector<double> sum(r.size(), 0.0);
            int count = 0;
            const auto add = [&](int vv, int ll) {
                const float* run = D.run(b, vv, ll);
                for (size_t k = 0; k < r.size(); ++k) sum[k] += run[k];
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
            float* out = fills[task / D.block_count()].data() + p0 + r.begin;
            for (size_t k = 0; k < r.size(); ++k) out[k] = float(sum[k] / count);
        });
    });
    for (size_t i = 0; i < missing.size(); ++i) {
        src.gather(fills[i].data(), 1);  // other processes' pixel ranges
        src.set_fill(missing[i].first, missing[i].second, std::move(fills[i]));
    }
}

// Out of core, completion chooses between the two simple fills by held-out error (as
// fitting/completion.h does in memory, without its alternating candidates, each of which
// would cost a fit's passes): some present samples are hidden, both fills are predicted for
// them from the others and scored against their values, and the better one fills the
// missing samples from every present sample. One pass (two when both fills of every missing
// sample would take more than a quarter of the budget).
struct SimpleFillChoice {
    std::string fill;
    double error = 0;  ///< the chosen fill's relative error on the hidden samples
    size_t held_out = 0;
};

// At most this many samples hidden out of core: enough to tell two fills apart, and each
// costs two interpolations per slab.
constexpr size_t kStreamedHeldOut = 48;

// Whether both fills of every missing sample fit a quarter of the budget (one pass).
bool both_fills_fit(size_t missing, size_t pixels, size_t budget) {
    return 2 * missing * pixels * sizeof(float) <= budget / 4;
}

SimpleFillChoice choose_simple_fill(PackedSource& src, const std::vector<Direction>& views,
                                    const std::vector<Direction>& lights,
                                    const std::vector<std::pair<int, int>>& missing) {
    const size_t budget = src.memory_budget();
    using Sample = std::pair<int, int>;
    const int V = src.views(), L = src.lights();
    const size_t P = src.pixels(), M = missing.size();
    std::vector<char> measured(size_t(V) * size_t(L), 1);
    for (auto [v, l] : missing) measured[size_t(v) * size_t(L) + size_t(l)] = 0;
    std::vector<Sample> present;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            if (measured[size_t(v) * size_t(L) + size_t(l)]) present.emplace_back(v, l);
    const std::vector<Sample> hidden = held_out_samples(present, M, kStreamedHeldOut);
    std::vector<char> known = measured;
    for (auto [v, l] : hidden) known[size_t(v) * size_t(L) + size_t(l)] = 0;
    std::vector<Sample> known_list;
    for (const Sample& s : present)
        if (known[size_t(s.first) * size_t(L) + size_t(s.second)]) known_list.push_back(s);
    const size_t H = hidden.size();

    // One slab: the hidden samples scored (errors[h]: mean, neighbours, truth energy) and
    // the missing samples' fills written at p0 (into the images that are not empty).
    std::vector<std::array<double, 3>> errors(H, {0, 0, 0});
    std::vector<std::vector<float>> mean_fill(M), neighbour_fill_of(M);
    const auto visit = [&](bool score, const DataTensor& D, size_t p0) {
        const size_t n = D.pixels();
        std::vector<float> mean_known(n), mean_all(n);
        if (score) pixel_mean_fill(D, known_list, mean_known.data());
        pixel_mean_fill(D, present, mean_all.data());
        tbb::parallel_for(size_t(0), (score ? H : 0) + M, [&](size_t task) {
            std::vector<float> guess(n);
            if (task < (score ? H : 0)) {
                const auto [v, l] = hidden[task];
                std::vector<float> truth(n);
                D.get_image(v, l, truth.data());
                if (!neighbour_fill(D, views, lights, known, v, l, guess.data()))
                    guess = mean_known;
                for (size_t p = 0; p < n; ++p) {
                    const double t = truth[p], a = mean_known[p] - t, b = guess[p] - t;
                    errors[task][0] += a * a;
                    errors[task][1] += b * b;
                    errors[task][2] += t * t;
                }
                return;
            }
            const size_t i = task - (score ? H : 0);
            const auto [v, l] = missing[i];
            if (!mean_fill[i].empty()) std::copy_n(mean_all.data(), n, mean_fill[i].data() + p0);
            if (!neighbour_fill_of[i].empty()) {
                if (!neighbour_fill(D, views, lights, measured, v, l, guess.data()))
                    guess = mean_all;
                std::copy_n(guess.data(), n, neighbour_fill_of[i].data() + p0);
            }
        });
    };
    const bool both = both_fills_fit(M, P, budget);
    if (both)
        for (size_t i = 0; i < M; ++i)
            mean_fill[i].assign(P, 0.0f), neighbour_fill_of[i].assign(P, 0.0f);
    src.for_each_slab("completion: choosing the fill",
                      [&](const DataTensor& D, size_t p0) { visit(true, D, p0); });
    Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(3, 1);
    for (const auto& e : errors)
        for (int k = 0; k < 3; ++k) sums(k, 0) += e[size_t(k)];
    src.sum(sums);  // the other processes' pixels
    // No hidden samples (a tiny set): the neighbours, which follow the sampling.
    const bool use_mean = sums(0, 0) < sums(1, 0);
    if (!both) {
        for (size_t i = 0; i < M; ++i)
            (use_mean ? mean_fill : neighbour_fill_of)[i].assign(P, 0.0f);
        src.for_each_slab("completion: filling",
                          [&](const DataTensor& D, size_t p0) { visit(false, D, p0); });
    }
    for (size_t i = 0; i < M; ++i) {
        std::vector<float>& fill = use_mean ? mean_fill[i] : neighbour_fill_of[i];
        src.gather(fill.data(), 1);
        src.set_fill(missing[i].first, missing[i].second, std::move(fill));
        mean_fill[i] = std::vector<float>();
        neighbour_fill_of[i] = std::vector<float>();
    }
    SimpleFillChoice c;
    c.fill = use_mean ? "pixel mean" : "neighbours";
    c.held_out = H;
    const double truth = sums(2, 0), err = sums(use_mean ? 0 : 1, 0);
    c.error = truth > 0 ? std::sqrt(err / truth) : std::sqrt(err);
    return c;
}

}  // namespace

TensorTexture fit_streamed(PackedSource& src, int width, int height, int channels,
                           std::vector<Direction> views, std::vector<Direction> lights,
                           const TuckerOptions& options, std::vector<std::pair<int, int>> missing) {
    const int V = src.views(), L = src.lights();
    const size_t P = src.pixels();
    if (int(views.size()) != V || int(lights.size()) != L)
        throw Error(fmt::format("fit: {} view and {} light directions for a {} x {} tensor",
                                views.size(), lights.size(), V, L));
    if (missing.size() == size_t(V) * size_t(L)) throw InputError("", "no captured samples to fit");
    const int passes_per_fit = 3 + 2 * options.hooi_sweeps;
    // Held-out: the better simple fill, then one fit; alternating: fit and refill.
    const bool alternate = !missing.empty() && options.completion == CompletionMethod::Alternating;
    SimpleFillChoice chosen;
    if (alternate) {
        src.set_expected_passes(src.passes() + 1 + passes_per_fit);
        start_fills(src, missing);
    } else if (!missing.empty()) {
        const int choice_passes = both_fills_fit(missing.size(), P, src.memory_budget()) ? 1 : 2;
        src.set_expected_passes(src.passes() + choice_passes + passes_per_fit);
        chosen = choose_simple_fill(src, views, lights, missing);
    }

    src.track_peak();
    double present_peak = 0;
    bool first_fit = true;
    AlternatingCompletion done = alternate_fit_and_refill(
        alternate ? missing : std::vector<std::pair<int, int>>(), P, options,
        [&](FloatBuffer recycled, FitReport* report) {
            src.set_expected_passes(src.passes() + passes_per_fit);
            TuckerModel m = fit_tucker(src, options, report, std::move(recycled));
            if (first_fit) present_peak = src.max(src.peak());  // tracked in its first pass
            first_fit = false;
            return m;
        },
        [&](int v, int l, const std::vector<float>& filled) {
            const std::vector<float>& old = *src.fill(v, l);
            double diff = 0;
            for (size_t p = 0; p < P; ++p) {
                const double d = double(filled[p]) - old[p];
                diff += d * d;
            }
            src.set_fill(v, l, filled);
            return diff;
        });
    TuckerModel& model = done.model;
    const FitReport& fit = done.fit;
    const int iterations = done.iterations;
    const double change = done.change;
    std::vector<float> image(P);

    TensorTexture t;
    t.tucker = std::move(model);
    t.width = width;
    t.height = height;
    t.channels = channels;
    t.channel_layout = default_channel_layout(channels);
    t.views = std::move(views);
    t.lights = std::move(lights);
    FitStatistics& s = t.stats;
    s.data_energy = fit.data_energy;
    s.residual_energy = fit.residual_energy;
    s.discarded_energy = fit.discarded_energy;
    s.missing = missing.size();
    s.completion_iterations = alternate ? iterations : 0;
    s.completion_change = change;
    s.hooi_sweeps = options.hooi_sweeps;
    double values = double(V) * L * double(P), peak = present_peak;
    if (alternate) {
        // The tensor as fitted, filled samples included (as fit_tensor_texture reports it).
        for (auto [v, l] : missing)
            for (float x : *src.fill(v, l)) peak = std::max(peak, double(std::fabs(x)));
    } else if (!missing.empty()) {
        // Over the measured samples: the filled ones' energy and residual taken out.
        double fill_energy = 0, fill_residual = 0;
        for (auto [v, l] : missing) {
            t.tucker.reconstruct(v, l, image.data());
            const std::vector<float>& f = *src.fill(v, l);
            for (size_t p = 0; p < P; ++p) {
                const double d = double(image[p]) - f[p];
                fill_energy += double(f[p]) * f[p];
                fill_residual += d * d;
            }
        }
        s.data_energy = std::max(0.0, s.data_energy - fill_energy);
        s.residual_energy = std::max(0.0, s.residual_energy - fill_residual);
        s.completion_fill = chosen.fill;
        s.completion_held_out = chosen.held_out;
        s.completion_change = chosen.error;
        values = (double(V) * L - double(missing.size())) * double(P);
    }
    s.peak = peak;
    s.rmse = std::sqrt(s.residual_energy / values);
    s.psnr_db = psnr_db(s.peak, s.rmse);
    return t;
}

TensorTexture fit_packed(const PackedTensor& pack, std::vector<Direction> views,
                         std::vector<Direction> lights, const TuckerOptions& options,
                         const PackedFitOptions& fit, PackedFitReport* report) {
    const size_t need =
        in_memory_tensor_bytes(pack.views(), pack.lights(), pack.pixels(), pack.block_pixels());
    if (!fit.force_stream && need <= fit.memory) {
        DataTensor D = pack.load(fit.quiet);
        if (report) *report = PackedFitReport{};
        return fit_tensor_texture(D, std::move(views), std::move(lights), options);
    }
    StreamOptions so;
    so.memory = fit.memory;
    so.quiet = fit.quiet;
    so.page_cache = fit.page_cache;
    so.cancel = options.cancel;
    PackedSource src(pack, so);
    std::vector<std::pair<int, int>> missing;
    for (int v = 0; v < pack.views(); ++v)
        for (int l = 0; l < pack.lights(); ++l)
            if (!pack.present(v, l)) missing.emplace_back(v, l);
    TensorTexture t = fit_streamed(src, pack.width(), pack.height(), pack.channels(),
                                   std::move(views), std::move(lights), options, missing);
    if (report) {
        report->streamed = true;
        report->slab_blocks = src.slab_blocks();
        report->slabs = src.slabs();
        report->passes = src.passes();
        report->dropped_behind = src.dropping_behind();
        report->read_wait_seconds = src.read_wait_seconds();
        report->bytes_read = src.bytes_read();
    }
    return t;
}

}  // namespace btf
