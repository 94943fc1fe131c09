// Completion of missing samples chosen by held-out error: some present samples are hidden,
// and candidate fills of the missing and hidden samples are scored on the hidden ones: the
// pixel mean of the present samples, the interpolation of the neighbouring measured samples
// (same light across views, same view across lights), the best prediction of alternating fit
// and reconstruction (early stopping: after each fit the model's prediction at the hidden
// samples is scored, the best kept), and the least-squares blend of these three (its weights
// fitted on one half of the hidden samples and scored on the other, both ways, so its score is
// not optimistic). The best-scoring one fills the missing samples, so the fill is never worse
// on the hidden samples than the better simple fill. Fills are non-negative. The final model
// is fitted to the tensor with the chosen fill, then (options.completion_corrections) refitted
// with the fill pushed by the gap between the model's prediction at the missing samples and
// the chosen fill, while that gap shrinks: the model's prediction there follows the chosen
// fill, not a blur of it through the factors. When the chosen fill is a simple one (or a blend
// of them), its simple parts are computed again from all the measured samples for the final
// fill. Its statistics are reported over the present samples only, the model's expected error
// at the missing samples (the fill's hidden-sample error and the model's departure from the
// fill) beside them.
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
    std::string fill = "none";  ///< "pixel mean", "neighbours", "completion" or "blend"
    int fits = 0;               ///< completion fits run (not counting the final fit)
    int chosen_fit = 0;         ///< fit whose prediction was kept (0: none, a simple fill won)
    int corrections = 0;        ///< correction fits kept (the prediction pulled to the fill)
    /// Relative RMSE (||x − truth|| / ||truth||) on the hidden samples of each candidate: the
    /// pixel mean, the neighbours' interpolation, the completion's best prediction and the
    /// blend (infinite when not tried); estimated_error is the chosen one's.
    double mean_error = 0, neighbour_error = 0, completion_error = 0, blend_error = 0,
           estimated_error = 0;
    /// The final model's departure from the chosen fill at the missing samples (RMSE relative
    /// to the hidden samples' energy per sample): its ranks cannot hold an arbitrary fill.
    /// model_error, the expected relative error of the model's prediction there, is
    /// hypot(estimated_error, model_gap) (the departure taken as independent of the fill's error;
    /// measured on coins at ranks (12, 8): 0.899 expected, 0.866 true). Only at ranks that hold the
    /// data is the model's prediction as good as the fill.
    double model_gap = 0, model_error = 0;
    std::vector<double> blend_weights;  ///< of mean, neighbours, completion (fill "blend")
    /// The final fit over the present samples only: ||D||², ||D − D̂||², largest |value|,
    /// sample count.
    double present_energy = 0, present_residual = 0, present_peak = 0;
    size_t present = 0;
};

/// The present samples hidden to choose a fill when `missing` samples are missing: as many
/// as are missing, between 1/30 and 1/10 of the present ones, at most `at_most` (none for
/// tiny sets), picked by a fixed shuffle.
std::vector<std::pair<int, int>> held_out_samples(std::vector<std::pair<int, int>> present,
                                                  size_t missing, size_t at_most = size_t(-1));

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
