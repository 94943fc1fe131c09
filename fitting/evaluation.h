// Evaluation of a TensorTexture against measured images: per-sample and summary RMSE and
// PSNR, model size and compression ratio, and baselines in the same table — PCA (SVD of
// the image ensemble) at equal storage, the nearest measured sample, and linear blending of
// the measured images with the same interpolation weights the model uses (radiance clamped
// at zero for all of them, as synthesis does).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "fitting/dataset_tensor.h"
#include "fitting/interpolation.h"
#include "fitting/tensor_texture.h"

namespace btf {

/// One method's summary over all scored samples.
struct MethodSummary {
    std::string name;
    size_t stored_values = 0;  ///< floats the method keeps
    double compression = 0;    ///< raw image values / stored values
    double rmse = 0;           ///< over every value of every scored sample
    double psnr_db = 0;        ///< from rmse and the test images' peak
    double worst_psnr_db = 0;  ///< the lowest per-sample PSNR
};

/// Errors of every method for one test sample.
struct SampleErrors {
    int view = 0, light = 0;
    Direction view_dir, light_dir;
    std::vector<double> rmse;  ///< per method, in the order of Evaluation::methods
};

struct Evaluation {
    std::vector<MethodSummary> methods;
    std::vector<SampleErrors> samples;
    double peak = 0;         ///< largest |value| of the test images: the PSNR reference
    size_t raw_values = 0;   ///< values of the training images (V·L·P)
    int pca_components = 0;  ///< PCA rank at equal storage (0 without baselines)
    bool baselines = false;  ///< false when no training images were given
};

/// The training images' Gram eigendecomposition, kept between evaluations against the same
/// training tensor (a rank sweep): the PCA baseline's costliest step, done once.
struct PcaCache;
std::shared_ptr<PcaCache> make_pca_cache();

struct EvaluationOptions {
    bool quiet = true;
    /// Optional: reused by every call given the same cache and the same `train` object.
    std::shared_ptr<PcaCache> pca_cache;
    /// The interpolation of the model's coefficient rows and of the baselines' blends.
    InterpolationScheme interpolation = InterpolationScheme::Auto;
};

/// Scores `model` on every captured image of `test` (at its sampling's directions).
/// `train` holds the measured images the baselines use (usually those the model was fitted
/// on); nullptr scores the model alone.
Evaluation evaluate_model(const TensorTexture& model, const DatasetTensor& test,
                          const DatasetTensor* train, const EvaluationOptions& options = {});

/// True when the dataset was sampled at exactly the model's directions (same counts, each
/// within 1e-6 rad): the images the model was (presumably) fitted on.
bool same_samples(const TensorTexture& model, const DatasetTensor& data);

/// The summary table (and one line per sample when asked), as printed by `btf eval`.
std::string format_evaluation(const Evaluation& e, bool per_sample);

/// Per-sample errors as CSV: view, light, angles, then RMSE and PSNR per method.
std::string evaluation_csv(const Evaluation& e);

}  // namespace btf
