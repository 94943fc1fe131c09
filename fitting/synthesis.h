// Synthesis: the image of a TensorTexture for any view and light direction. The view and
// light coefficient vectors are interpolated from the rows of U_view and U_light over the
// sampled directions (DirectionInterpolator: cubic across and along rings for ring
// samplings, barycentric on a spherical triangulation otherwise), then contracted with
// the basis in the cheaper order: coefficients first (Rv·Rl numbers, or Rp after Z when the
// pixel mode is truncated), then one pass over the basis images. Radiance is clamped at
// zero: the cubic weights' small negative lobes (and the model's truncation) cannot make it
// negative.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "core/image.h"
#include "fitting/interpolation.h"
#include "fitting/tensor_texture.h"

namespace btf {

/// One frame of a synthesis path.
struct PathFrame {
    Direction view, light;
};

class Synthesizer {
  public:
    /// Keeps a reference to `model`, which must outlive the synthesizer.
    explicit Synthesizer(const TensorTexture& model,
                         InterpolationScheme scheme = InterpolationScheme::Auto);

    const TensorTexture& model() const { return model_; }
    const DirectionInterpolator& view_interpolator() const { return view_mesh_; }
    const DirectionInterpolator& light_interpolator() const { return light_mesh_; }

    /// The image-space coefficients: the basis images' weights (Rp of them when the pixel
    /// mode is truncated, else Rv·Rl).
    std::vector<float> coefficients(const Direction& view, const Direction& light) const;
    /// Writes pixels() values (interleaved channels, row 0 at the top); parallel.
    void render(const Direction& view, const Direction& light, float* out) const;
    Image render(const Direction& view, const Direction& light) const;
    /// Renders one image per frame into `out` (frames.size() × pixels() values) with one read
    /// of the basis for the whole batch; render() reads it once per image.
    void render_batch(const std::vector<PathFrame>& frames, float* out) const;

  private:
    const TensorTexture& model_;
    DirectionInterpolator view_mesh_, light_mesh_;
};

/// out[r] = sum_i C[r · n + i] · images[i] for r < rows: `rows` images of `pixels` values
/// from n basis images (row-major C, rows × n), in parallel over pixel ranges; the basis is
/// read once for all rows, so a batch costs little more than one image. With
/// `non_negative`, values below zero become zero.
void combine_images(const float* C, int rows, int n, const float* images, size_t pixels, float* out,
                    bool non_negative = false);

/// An orbit: `frames` steps of 360°/frames in azimuth for the view and/or the light, from
/// the given start directions (elevations kept).
std::vector<PathFrame> orbit_path(const Direction& view, const Direction& light, int frames,
                                  bool move_view, bool move_light);

/// The file name of frame i for an output pattern: a run of '#' becomes the zero-padded
/// frame number; without one, "_####" goes before the extension.
std::filesystem::path frame_path(const std::filesystem::path& pattern, int frame, int frames);

/// Renders every frame to an EXR (half float) with the directions in the header, calling
/// `progress` after each. Returns the paths written.
std::vector<std::filesystem::path> render_path(const Synthesizer& synth,
                                               const std::vector<PathFrame>& path,
                                               const std::filesystem::path& pattern,
                                               const std::function<void()>& progress = {});

}  // namespace btf
