#include "fitting/tensor_texture.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "fitting/completion.h"

namespace btf {

double psnr_db(double peak, double rmse) {
    if (rmse <= 0) return std::numeric_limits<double>::infinity();
    return 20.0 * std::log10(peak / rmse);
}

std::string default_channel_layout(int channels) {
    switch (channels) {
        case 1:
            return "Y";
        case 2:
            return "YA";
        case 3:
            return "RGB";
        case 4:
            return "RGBA";
        default:
            return fmt::format("C{}", channels);
    }
}

namespace {

void check_directions(const DataTensor& D, const std::vector<Direction>& views,
                      const std::vector<Direction>& lights) {
    if (int(views.size()) != D.views() || int(lights.size()) != D.lights())
        throw Error(fmt::format("fit: {} view and {} light directions for a {} x {} tensor",
                                views.size(), lights.size(), D.views(), D.lights()));
}

// The model around a fitted decomposition of D (as fitted: filled samples included).
TensorTexture make_texture(const DataTensor& D, TuckerModel tucker, const FitReport& report,
                           std::vector<Direction> views, std::vector<Direction> lights,
                           const TuckerOptions& options, const CompletionReport* completion) {
    TensorTexture model;
    model.tucker = std::move(tucker);
    model.width = D.width();
    model.height = D.height();
    model.channels = D.channels();
    model.channel_layout = default_channel_layout(D.channels());
    model.views = std::move(views);
    model.lights = std::move(lights);

    FitStatistics& s = model.stats;
    s.data_energy = report.data_energy;
    s.residual_energy = report.residual_energy;
    s.discarded_energy = report.discarded_energy;
    s.missing = report.missing;
    s.completion_iterations = report.completion_iterations;
    s.completion_change = report.completion_change;
    s.hooi_sweeps = options.hooi_sweeps;
    // Over the measured samples when completion says what they are; else the tensor as
    // fitted (filled samples included, as the alternating and streamed fits report it).
    s.peak = D.max_abs(completion != nullptr);
    double values = double(D.views()) * D.lights() * double(D.pixels());
    if (completion && completion->missing > 0) {
        s.data_energy = completion->present_energy;
        s.residual_energy = completion->present_residual;
        s.completion_fill = completion->fill;
        s.completion_held_out = completion->held_out;
        values = double(completion->present) * double(D.pixels());
    }
    s.rmse = std::sqrt(s.residual_energy / values);
    s.psnr_db = psnr_db(s.peak, s.rmse);
    return model;
}

}  // namespace

TensorTexture fit_tensor_texture(DataTensor& D, std::vector<Direction> views,
                                 std::vector<Direction> lights, const TuckerOptions& options) {
    check_directions(D, views, lights);
    FitReport report;
    if (options.completion == CompletionMethod::Alternating) {
        TuckerModel tucker = fit_with_completion(D, options, &report);
        return make_texture(D, std::move(tucker), report, std::move(views), std::move(lights),
                            options, nullptr);
    }
    CompletionReport completion;
    TuckerModel tucker =
        fit_with_heldout_completion(D, views, lights, options, &report, &completion);
    return make_texture(D, std::move(tucker), report, std::move(views), std::move(lights), options,
                        &completion);
}

TensorTexture fit_tensor_texture(const DataTensor& D, std::vector<Direction> views,
                                 std::vector<Direction> lights, const TuckerOptions& options) {
    check_directions(D, views, lights);
    if (D.missing_count() > 0)
        throw Error(
            fmt::format("fit: the tensor lacks {} samples; filling them needs a "
                        "writable tensor",
                        D.missing_count()));
    FitReport report;
    TuckerModel tucker = fit_tucker(D, options, &report);
    return make_texture(D, std::move(tucker), report, std::move(views), std::move(lights), options,
                        nullptr);
}

}  // namespace btf
