// Cross-validation of Tucker ranks without extra renders: every k-th sample of each ring of
// the view and light samplings is held out (fold f holds out the samples at positions
// f, f + k, ... of each ring; the pole and rings of fewer than k samples are kept), the model
// is fitted on the remaining views × lights, and each held-out pair (a held-out view or a
// held-out light) is predicted by synthesis at its directions from the interpolated factor
// rows (DirectionInterpolator, as btf synth does) and scored. Missing samples are filled once
// by the neighbours' interpolation and never scored. PSNR is against the peak of the present
// samples. Pixels may be subsampled (every s-th texel in x and y) to make it cheap.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "core/cancel.h"
#include "core/direction.h"
#include "fitting/data_tensor.h"
#include "fitting/interpolation.h"
#include "fitting/tucker.h"

namespace btf {

struct CrossValidationOptions {
    /// Rank pairs to score (pixel rank 0: untruncated). Empty: default_rank_grid.
    std::vector<TuckerRanks> candidates;
    int every = 4;  ///< hold out every k-th sample of each ring (k >= 2)
    int folds = 0;  ///< folds run (offsets 0, 1, ... < every); 0: all `every` of them
    /// Fit and score every s-th texel in x and y; 0: the smallest step leaving at most 64
    /// texels a side (a 256² capture: every 4th).
    int texel_step = 0;
    InterpolationScheme interpolation = InterpolationScheme::Auto;
    TuckerOptions fit;  ///< other fit options (HOOI sweeps, cancel); ranks are set per candidate
    /// Called after each candidate is scored on all folds: its index and the candidate count.
    std::function<void(size_t, size_t)> on_candidate;
};

/// One candidate's result.
struct CrossValidationRow {
    TuckerRanks ranks;         ///< as asked (each fold fits min(rank, training samples))
    double rmse = 0;           ///< over all held-out values of all folds
    double psnr_db = 0;        ///< 20 log10(peak / rmse)
    double storage_bytes = 0;  ///< the .ttex file (half-float basis) at these ranks, full data
};

struct CrossValidation {
    std::vector<CrossValidationRow> rows;  ///< in the order of the candidates
    size_t held_out_pairs = 0;             ///< pairs scored, all folds together
    int folds = 0;
    double peak = 0;
    int texel_step = 1;  ///< as used
};

/// Size in bytes of a .ttex file with a half-float basis for a views × lights model of
/// `pixels` values per image at `ranks` (pixel rank 0), as write_ttex lays it out.
double ttex_half_bytes(int views, int lights, size_t pixels, const TuckerRanks& ranks);

/// A small default grid: rank pairs in the proportion of views to lights, from about a
/// quarter of each up to all of them (distinct, ascending).
std::vector<TuckerRanks> default_rank_grid(int views, int lights);

/// Runs the cross-validation of D (its present samples) sampled at `views` × `lights`.
/// InputError when a fold leaves nothing held out (too few samples per ring for `every`).
CrossValidation cross_validate(const DataTensor& D, const std::vector<Direction>& views,
                               const std::vector<Direction>& lights,
                               const CrossValidationOptions& options);

/// The table: one line per candidate (ranks, .ttex bytes, held-out RMSE and PSNR), the row
/// `chosen` marked (none when chosen >= rows).
std::string format_cross_validation(const CrossValidation& cv, size_t chosen);

/// The row with the smallest storage whose PSNR is within `margin_db` of the best row's
/// (ties: the higher PSNR).
size_t choose_by_margin(const CrossValidation& cv, double margin_db);

}  // namespace btf
