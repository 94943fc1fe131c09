// Tucker decomposition of the data tensor (N-mode SVD, Vasilescu & Terzopoulos):
// D ≈ T ×_view U_view ×_light U_light, with T = Z ×_pixel U_pixel the TensorTexture basis.
// Mode Gram matrices are accumulated block by block over pixel ranges (never unfolding D),
// factors come from symmetric eigensolvers, truncation is sequential (ST-HOSVD: the small
// modes in the cheaper order — lights first for the 37 × 21 set — then pixels), optionally
// refined by HOOI sweeps, and missing samples are filled by
// alternating fit and reconstruction (tensor completion).
#pragma once

#include <Eigen/Dense>
#include <functional>
#include <optional>
#include <vector>

#include "core/cancel.h"
#include "fitting/data_tensor.h"
#include "fitting/float_buffer.h"
#include "fitting/tensor_source.h"

namespace btf {

/// Ranks of the decomposition. pixel = 0 keeps the pixel mode untruncated (T stored whole).
struct TuckerRanks {
    int view = 0, light = 0, pixel = 0;
};

/// Ranks a tensor of `views` × `lights` can have (0: chosen by energy, or the pixel mode
/// untruncated); InputError "ranks (40, 8): view rank 40 exceeds the 37 views" otherwise.
void check_ranks(const TuckerRanks& ranks, int views, int lights);

/// Which small mode ST-HOSVD truncates first (the second one's Gram is of D projected on the
/// first's factor).
enum class ModeOrder { ViewFirst, LightFirst };

/// Multiply–adds per pixel value of an ST-HOSVD fit in `order`: the first mode's Gram of D,
/// the projection on it with the second mode's Gram, and the basis (two projections, in the
/// cheaper order). Symmetric Grams count each pair of rows once.
double st_hosvd_cost(int views, int lights, int view_rank, int light_rank, ModeOrder order);

/// The order of least cost for the given ranks (full ranks where they are not given, as
/// ranks chosen by energy are not known before the fit).
ModeOrder cheapest_mode_order(int views, int lights, const std::optional<TuckerRanks>& ranks);

/// How missing samples are filled before the final fit.
enum class CompletionMethod {
    /// The fill chosen by held-out error (fitting/completion.h); needs the tensor in memory.
    HeldOut,
    /// Alternating fit and refill until the filled samples change by less than the
    /// tolerance (fit_with_completion; alternate_fit_and_refill).
    Alternating,
};

struct TuckerOptions {
    /// Ranks given; when absent they are chosen per mode by `energy`.
    std::optional<TuckerRanks> ranks;
    /// Fraction of each mode Gram's trace to retain when choosing ranks.
    double energy = 0.999;
    /// Truncation order of the small modes; by default the cheapest (cheapest_mode_order).
    std::optional<ModeOrder> mode_order;
    /// HOOI refinement sweeps over the view and light modes after the ST-HOSVD.
    int hooi_sweeps = 0;
    /// Tensor completion: stop when the relative change of the filled samples is below this,
    /// or after this many fits.
    double completion_tolerance = 1e-4;
    int completion_max_iterations = 100;
    /// Held-out completion (fitting/completion.h): stop when the held-out error stops
    /// improving; false runs all completion_max_iterations fits (keeping the best fill).
    bool completion_early_stop = true;
    CompletionMethod completion = CompletionMethod::HeldOut;
    /// Held-out completion: at most this many correction fits pulling the final model's
    /// prediction at the missing samples towards the chosen fill (fitting/completion.h).
    int completion_corrections = 1;
    /// Called after each completion fit with the fit count and the filled samples' change.
    std::function<void(int, double)> on_completion_step;
    /// Asked on the calling thread before each pass over the tensor and each completion fit;
    /// when it says stop, the fit throws btf::Cancelled.
    CancelCheck cancel;
};

/// A fitted decomposition (float factors for the kernels, double spectra for reporting).
struct TuckerModel {
    int views = 0, lights = 0;
    size_t pixels = 0;
    Eigen::MatrixXf U_view, U_light;  ///< views × Rv, lights × Rl; orthonormal columns
    /// Without pixel truncation: the basis T as Rv·Rl images of `pixels` values,
    /// image r·Rl + s belonging to view factor r and light factor s.
    FloatBuffer basis;
    /// With pixel truncation (pixel rank Rp > 0): U_pixel as Rp orthonormal images and
    /// Z (Rp × Rv·Rl) such that basis image k = sum_q Z(q, k) · U_pixel[q]; `basis` is empty.
    FloatBuffer U_pixel;
    Eigen::MatrixXf Z;
    /// Eigenvalues (descending) of the view and light Grams (the mode truncated first: of D;
    /// the other: after that truncation), and the pixel Gram of the basis (empty without
    /// pixel truncation).
    Eigen::VectorXd spectrum_view, spectrum_light, spectrum_pixel;

    int view_rank() const { return int(U_view.cols()); }
    int light_rank() const { return int(U_light.cols()); }
    int pixel_rank() const { return int(Z.rows()); }
    bool pixel_truncated() const { return pixel_rank() > 0; }
    /// The coefficients c (Rv·Rl) for view/light factor rows a, b: c[r·Rl + s] = a[r]·b[s].
    std::vector<float> coefficients(const float* a, const float* b) const;
    /// image = sum_k c[k] · basis image k (any pixel truncation applied). `out` has `pixels`.
    void synthesize(const std::vector<float>& c, float* out) const;
    /// The model's reconstruction of sample (view, light).
    void reconstruct(int view, int light, float* out) const;
    /// Basis image k (k < Rv·Rl) into `out`.
    void basis_image(int k, float* out) const;
    /// Floats stored: factors plus basis (or U_pixel and Z).
    size_t stored_values() const;
};

/// What a fit did and how well it fits.
struct FitReport {
    TuckerRanks ranks;
    double data_energy = 0;       ///< ||D||² over the tensor as fitted (filled samples incl.)
    double residual_energy = 0;   ///< ||D − D̂||² over the same tensor
    double discarded_energy = 0;  ///< sum of discarded mode eigenvalues (ST-HOSVD: equals it)
    size_t missing = 0;           ///< samples filled by completion
    int completion_iterations = 0;
    double completion_change = 0;            ///< last relative change of the filled samples
    ModeOrder order = ModeOrder::ViewFirst;  ///< the small modes' truncation order
    /// Wall time of the last fit's passes: the first mode's Gram, the second's (+ HOOI),
    /// basis, pixel mode.
    double seconds_first_mode = 0, seconds_second_mode = 0, seconds_basis = 0, seconds_pixel = 0;
};

/// Eigen-decomposition of a symmetric matrix, eigenvalues descending; each eigenvector's
/// largest-magnitude entry made positive so results are deterministic.
struct SymmetricEigen {
    Eigen::VectorXd values;
    Eigen::MatrixXd vectors;
};
SymmetricEigen symmetric_eigen(const Eigen::MatrixXd& G);

/// For the leading k eigenpairs (λ_q, e_q) of the Gram matrix of n rows X: `whiten`
/// = Λ^-½ Eᵀ (k × n, row-major), mapping X to k orthonormal rows, and `coefficients`
/// = Λ^½ Eᵀ (k × n), the weights that rebuild each row of X from those: X ≈ coefficientsᵀ ·
/// (whiten · X).
struct GramFactors {
    std::vector<float> whiten;
    Eigen::MatrixXf coefficients;
};
GramFactors gram_factors(const SymmetricEigen& e, int k);

/// Smallest rank whose leading eigenvalues hold at least `energy` of the total (>= 1).
int rank_for_energy(const Eigen::VectorXd& values, double energy);

/// Mode Gram matrices of D: G_view = D_(view) D_(view)ᵀ (views × views), likewise lights.
Eigen::MatrixXd view_gram(const DataTensor& D);
Eigen::MatrixXd light_gram(const DataTensor& D);

/// ST-HOSVD (and HOOI sweeps if asked) of D as it is (missing samples already filled).
/// `recycled`: a previous model's basis buffer, reused when its size fits, sparing the
/// first-touch cost of fresh memory (repeated fits during completion).
TuckerModel fit_tucker(const DataTensor& D, const TuckerOptions& options,
                       FitReport* report = nullptr, FloatBuffer recycled = {});
/// The same, reading the tensor through `source` (streamed from a packed store, or shared
/// by MPI ranks): one read per pass, as above; the tensor must have no missing samples or
/// hold them filled.
TuckerModel fit_tucker(TensorSource& source, const TuckerOptions& options,
                       FitReport* report = nullptr, FloatBuffer recycled = {});

/// Alternating completion, wherever the tensor lives: `fit(recycled, report)` fits the
/// tensor with its missing samples as filled now; after each fit every sample of `missing`
/// is given the model's reconstruction through `refill(view, light, image)`, which stores it
/// and returns the squared change. Stops when the relative change (of all the filled values)
/// is below options.completion_tolerance or after options.completion_max_iterations fits.
struct AlternatingCompletion {
    TuckerModel model;
    FitReport fit;
    int iterations = 0;  ///< fits run
    double change = 0;   ///< the last relative change
};
AlternatingCompletion alternate_fit_and_refill(
    const std::vector<std::pair<int, int>>& missing, size_t pixels, const TuckerOptions& options,
    const std::function<TuckerModel(FloatBuffer, FitReport*)>& fit,
    const std::function<double(int, int, const std::vector<float>&)>& refill);

/// Fits D, first filling its missing samples by iterating fit → reconstruct → refill until
/// the filled values change by less than the tolerance; D holds the filled values after.
TuckerModel fit_with_completion(DataTensor& D, const TuckerOptions& options,
                                FitReport* report = nullptr);

}  // namespace btf
