// Cross-validation of Tucker ranks without extra renders: every k-th sample of each ring of
// the view and light samplings is held out (fold f holds out the samples at positions
// f, f + k, ... of each ring; the pole and rings of fewer than k samples are kept), the model
// is fitted on the remaining views × lights, and each held-out pair (a held-out view or a
// held-out light) is predicted by synthesis at its directions from the interpolated factor
// rows (DirectionInterpolator, as btf synth does) and scored. Missing samples are filled once
// by the neighbours' interpolation and never scored. PSNR is against the peak of the present
// samples. Pixels may be subsampled (every s-th texel in x and y) to make it cheap. The held-out
// error is also taken to the full sampling's spacing (see spacing_order), and ranks are chosen
// by that estimate.
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "core/cancel.h"
#include "core/direction.h"
#include "fitting/data_tensor.h"
#include "fitting/interpolation.h"
#include "fitting/tucker.h"

namespace btf {

struct CrossValidationOptions {
    /// Ranks to score (pixel rank 0: the whole basis; a pixel rank at or beyond a fold's
    /// Rv·Rl also). Empty: default_candidates.
    std::vector<TuckerRanks> candidates;
    int every = 4;  ///< hold out every k-th sample of each ring (k >= 2)
    int folds = 0;  ///< folds run (offsets 0, 1, ... < every); 0: all `every` of them
    /// Fit and score every s-th texel in x and y; 0: the smallest step leaving at most 64
    /// texels a side (a 256² capture: every 4th).
    int texel_step = 0;
    InterpolationScheme interpolation = InterpolationScheme::Auto;
    /// A held-out sample lies in a gap twice the sampling's spacing; the novel directions of
    /// the full sampling in gaps of one spacing. The held-out error beyond the fit's own is
    /// taken as interpolation error shrinking as spacing^order in mean square
    /// (spacing_corrected_*): 0 leaves it as measured. The default 1 is the rate of
    /// interpolating across shadow and occlusion edges (the share of directions near an edge
    /// goes with the spacing), which dominate these images' held-out error; smooth shading
    /// converges faster. Measured (coins and corn, 64², 37 × 21, bench/novel_directions_bench):
    /// order 1 picks (26, 15) on coins, 0.01 dB below the best true held-out PSNR, and
    /// (19, 11) on corn, 0.54 dB below (1.18 and 1.43 dB uncorrected); order 1.5 picks
    /// (26, 15) on corn too (0.06 dB below) but, on a noise-limited tensor, counts the noise
    /// its larger ranks fit as interpolation error and picks a rank too large.
    double spacing_order = 1;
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
    double fit_rmse = 0;       ///< the folds' fits on their own training samples
    /// The held-out error taken to the full sampling's spacing (CrossValidationOptions::
    /// spacing_order): the fit's mean square plus the rest divided by 2^order.
    double spacing_corrected_rmse = 0, spacing_corrected_psnr_db = 0;
};

struct CrossValidation {
    std::vector<CrossValidationRow> rows;  ///< in the order of the candidates
    size_t held_out_pairs = 0;             ///< pairs scored, all folds together
    int folds = 0;
    double peak = 0;
    int texel_step = 1;  ///< as used
};

/// Size in bytes of a .ttex file with a half-float basis for a views × lights model of
/// `pixels` values per image at `ranks` (with a pixel rank: U_pixel in half float, Z in
/// float), as write_ttex lays it out.
double ttex_half_bytes(int views, int lights, size_t pixels, const TuckerRanks& ranks);

/// A small default grid: rank pairs in the proportion of views to lights, from about a
/// quarter of each up to all of them (distinct, ascending).
std::vector<TuckerRanks> default_rank_grid(int views, int lights);

/// `grid` (rank pairs with the whole basis) and the full view and light ranks with the pixel
/// mode truncated to 16, 32, 64, ... images while that stores at most half the whole basis
/// of `pixels` values per image. With the pixel mode truncated, lower view and light ranks
/// would save only the weights Z (Rp·Rv·Rl floats against Rp·pixels half floats) and lose
/// accuracy, so they are not candidates. On 64² coins and corn (bench_novel_directions)
/// (37, 21, 32) scores 0.23 and 0.13 dB above the full-rank model held out in 1/21 of its
/// storage (truncating the pixel mode drops components that interpolate badly).
std::vector<TuckerRanks> pixel_rank_grid(const std::vector<TuckerRanks>& grid, int views,
                                         int lights, size_t pixels);

/// The candidates cross-validation scores by default for D: pixel_rank_grid of
/// default_rank_grid at D's views, lights and pixels.
std::vector<TuckerRanks> default_candidates(const DataTensor& D);

/// Runs the cross-validation of D (its present samples) sampled at `views` × `lights`.
/// InputError when a fold leaves nothing held out (too few samples per ring for `every`).
CrossValidation cross_validate(const DataTensor& D, const std::vector<Direction>& views,
                               const std::vector<Direction>& lights,
                               const CrossValidationOptions& options);

/// "(V, L)", or "(V, L, P)" with a pixel rank.
std::string rank_text(const TuckerRanks& ranks);

/// The table: one line per candidate (ranks, .ttex bytes, held-out RMSE and PSNR), the row
/// `chosen` marked (none when chosen >= rows).
std::string format_cross_validation(const CrossValidation& cv, size_t chosen);

/// The row with the smallest storage whose PSNR at the full sampling's spacing
/// (spacing_corrected_psnr_db) is within `margin_db` of the best row's (ties: the higher).
/// Measured as held out, the PSNR favours small ranks: a held-out sample sits in a gap twice
/// the sampling's spacing whatever fraction is held out, where the fine factor components
/// interpolate worse than they would at the real spacing (coins 64², 37 × 21: as measured it
/// picks (9, 5), 1.18 dB below the best true held-out PSNR; corrected, (26, 15), 0.01 dB
/// below, bench/novel_directions_bench).
size_t choose_by_margin(const CrossValidation& cv, double margin_db);

}  // namespace btf
