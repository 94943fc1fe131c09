// TensorTexture: the learned model — the Tucker factors of a BTF data tensor together with
// what is needed to use them: image size and channel layout, the sampled view and light
// directions (the rows of U_view and U_light), and the fit's error statistics.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/direction.h"
#include "fitting/data_tensor.h"
#include "fitting/tucker.h"

namespace btf {

/// How well the model fits the tensor it was learned from.
/// How well the model fits the tensor it was learned from: over the present (measured)
/// samples only; filled samples are not data.
struct FitStatistics {
    double data_energy = 0;             ///< ||D||² over the present samples
    double residual_energy = 0;         ///< ||D − D̂||² over the present samples
    double discarded_energy = 0;        ///< sum of discarded mode eigenvalues (tensor as filled)
    double peak = 0;                    ///< largest |value| of the present samples: PSNR reference
    double rmse = 0;                    ///< sqrt(residual / present values)
    double psnr_db = 0;                 ///< 20 log10(peak / rmse)
    uint64_t missing = 0;               ///< samples filled by completion
    int32_t completion_iterations = 0;  ///< completion fits tried (fitting/completion.h)
    /// The model's expected relative error ||prediction − truth|| / ||truth|| at the missing
    /// samples: the fill's error on present samples hidden to choose it, with the model's
    /// departure from the fill (CompletionReport::model_error). Not stored in .ttex files.
    double completion_change = 0;
    int32_t hooi_sweeps = 0;
    std::string completion_fill;       ///< which fill was kept (empty: none needed / not known)
    uint64_t completion_held_out = 0;  ///< present samples hidden to choose it
};

struct TensorTexture {
    int width = 0, height = 0, channels = 0;
    std::string channel_layout;            ///< one letter per channel, e.g. "RGB"
    std::vector<Direction> views, lights;  ///< sample directions; index = sample id
    TuckerModel tucker;
    FitStatistics stats;

    size_t pixels() const { return size_t(width) * size_t(height) * size_t(channels); }
};

/// 20 log10(peak / rmse) in dB (infinite for a zero error).
double psnr_db(double peak, double rmse);

/// The usual channel names for a channel count: "Y", "YA", "RGB", "RGBA", else "C<n>".
std::string default_channel_layout(int channels);

/// Fits a TensorTexture to D (completing missing samples first with the fill chosen by
/// held-out error, fitting/completion.h; D holds them filled after).
/// `views`/`lights` are the sample directions of D's view and light indices.
TensorTexture fit_tensor_texture(DataTensor& D, std::vector<Direction> views,
                                 std::vector<Direction> lights, const TuckerOptions& options);
/// The same for a tensor without missing samples, which it only reads (a tensor that lacks
/// samples is an Error: completion writes them).
TensorTexture fit_tensor_texture(const DataTensor& D, std::vector<Direction> views,
                                 std::vector<Direction> lights, const TuckerOptions& options);

}  // namespace btf
