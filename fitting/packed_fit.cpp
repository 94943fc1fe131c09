#include "fitting/packed_fit.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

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
    if (!missing.empty()) {
        src.set_expected_passes(src.passes() + 1 + passes_per_fit);
        start_fills(src, missing);
    }

    src.set_expected_passes(src.passes() + passes_per_fit);
    src.track_peak();
    FitReport fit;
    TuckerModel model = fit_tucker(src, options, &fit);
    const double present_peak = src.max(src.peak());
    int iterations = 1;
    double change = 0;
    std::vector<float> image(P);
    while (!missing.empty()) {
        double diff = 0, norm = 0;
        for (auto [v, l] : missing) {
            model.reconstruct(v, l, image.data());
            const std::vector<float>& old = *src.fill(v, l);
            for (size_t p = 0; p < P; ++p) {
                const double d = double(image[p]) - old[p];
                diff += d * d;
                norm += double(image[p]) * image[p];
            }
            src.set_fill(v, l, image);
        }
        change = norm > 0 ? std::sqrt(diff / norm) : std::sqrt(diff);
        if (options.on_completion_step) options.on_completion_step(iterations, change);
        if (change < options.completion_tolerance ||
            iterations >= options.completion_max_iterations)
            break;
        check_cancel(options.cancel, "fit");
        src.set_expected_passes(src.passes() + passes_per_fit);
        model = fit_tucker(src, options, &fit, std::move(model.basis));
        ++iterations;
    }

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
    s.completion_iterations = missing.empty() ? 0 : iterations;
    s.completion_change = change;
    s.hooi_sweeps = options.hooi_sweeps;
    // The tensor as fitted, filled samples included (as fit_tensor_texture reports it).
    double peak = present_peak;
    for (auto [v, l] : missing)
        for (float x : *src.fill(v, l)) peak = std::max(peak, double(std::fabs(x)));
    s.peak = peak;
    s.rmse = std::sqrt(s.residual_energy / (double(V) * L * double(P)));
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
