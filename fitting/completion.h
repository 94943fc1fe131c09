// Completion of missing samples chosen by held-out error: some present samples are hidden,
// the missing and hidden ones filled with the better (on the hidden samples) of two simple
// fills — the pixel mean of the present samples, or the interpolation of the neighbouring
// measured samples (same light across views, same view across lights) — and then refilled
// by alternating fit and reconstruction. After each fit the model's prediction at the hidden
// samples is scored; the fill whose model predicts them best is kept (early stopping: the
// simple fill itself when refilling does not help, so the choice is never worse on the
// hidden samples than a model fitted to the better simple fill). Fills are non-negative. The
// final model is fitted once to the tensor with the chosen fill; its statistics are
// reported over the present samples only, the hidden samples' error beside them.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/direction.h"
#include "fitting/data_tensor.h"
#include "fitting/tucker.h"

namespace btf {

/// What completion chose and how well it is expected to do.
struct CompletionReport {
    size_t missing = 0;         ///< samples filled
    size_t held_out = 0;        ///< present samples hidden to choose the fill
    std::string fill = "none";  ///< "pixel mean", "neighbours" or "completion"
    int fits = 0;               ///< completion fits run (not counting the final fit)
    int chosen_fit = 0;         ///< fit whose reconstruction was kept (0: the simple fill)
    /// Relative RMSE (||x − truth|| / ||truth||) on the hidden samples: of the pixel mean and
    /// the neighbours' interpolation as fills, and of the prediction of the model fitted to
    /// the chosen fill (the estimated error at the missing samples).
    double mean_error = 0, neighbour_error = 0, estimated_error = 0;
    /// The final fit over the present samples only: ||D||², ||D − D̂||², largest |value|,
    /// sample count.
    double present_energy = 0, present_residual = 0, present_peak = 0;
    size_t present = 0;
};

/// Per-pixel mean of the samples of D in `from`, into out (pixels() values).
void pixel_mean_fill(const DataTensor& D, const std::vector<std::pair<int, int>>& from, float* out);
/// The interpolation at sample (v, l) of the samples in `known` (a views × lights mask)
/// that share its light (across views) or its view (across lights), barycentric on their
/// triangulations, the two averaged; false when neither has a known sample.
bool neighbour_fill(const DataTensor& D, const std::vector<Direction>& views,
                    const std::vector<Direction>& lights, const std::vector<char>& known, int v,
                    int l, float* out);

/// Fills D's missing samples as described above (D holds the fill after; presence flags are
/// unchanged) and returns the model fitted to it. `report` gets the fit's report (over the
/// whole tensor as filled); `completion` what completion chose and the present-only figures.
/// At most options.completion_max_iterations fits are tried.
TuckerModel fit_with_heldout_completion(DataTensor& D, const std::vector<Direction>& views,
                                        const std::vector<Direction>& lights,
                                        const TuckerOptions& options, FitReport* report,
                                        CompletionReport* completion);

}  // namespace btf
