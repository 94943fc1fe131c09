// TexelShader: a TensorTexture evaluated per pixel — at any texture position, for any local
// view and light direction — fast enough to shade every pixel of a ray-traced frame with its
// own directions. What does not change per pixel is precomputed: the interpolated view and
// light coefficient rows on a table over the hemisphere (an octahedral map, bilinearly
// looked up), and the basis re-laid texel-major so one texel's coefficients for all channels
// are contiguous, with a mipmap pyramid of it (2 × 2 box filtered: the model is linear in
// the basis, so filtering the basis filters every image it makes). When every pixel shares
// the local light direction, the light mode is contracted once per frame (contract_light).
// Texture lookups wrap and filter bilinearly within the mip level nearest the pixel's
// footprint.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "fitting/interpolation.h"
#include "fitting/synthesis.h"
#include "fitting/tensor_texture.h"

namespace btf {

/// Octahedral map of the upper hemisphere onto [-1, 1]²: direction (x, y, z), z >= 0, goes to
/// (px + py, px − py) with (px, py) = (x, y) / (|x| + |y| + z). Cheap, no trigonometry.
Eigen::Vector2f hemisphere_to_square(const Eigen::Vector3f& d);
/// The inverse, a unit direction with z >= 0.
Eigen::Vector3f square_to_hemisphere(const Eigen::Vector2f& s);

/// Rows of a factor matrix interpolated over a spherical triangulation, tabulated on an
/// n × n octahedral grid over the hemisphere; lookups interpolate bilinearly between nodes.
class HemisphereTable {
  public:
    HemisphereTable(const DirectionInterpolator& mesh, const Eigen::MatrixXf& U, int n);
    int size() const { return n_; }
    int row_length() const { return cols_; }
    /// out (row_length values) ≈ the interpolated row for direction d (z > 0).
    void lookup(const Eigen::Vector3f& d, float* out) const;

  private:
    int n_ = 0, cols_ = 0;
    std::vector<float> rows_;  // n × n nodes × cols
};

struct TexelShaderOptions {
    /// Nodes per side of the direction tables (odd: the normal is a node).
    int table_size = 129;
};

/// Where a texture position falls: four texels (flat indices) and their bilinear weights.
struct TexelFootprint {
    int texel[4];
    float weight[4];
};

/// The footprint of texture coordinates (u, v) in tiles on a width × height texture: u runs
/// along x, v up the texture (row 0 is the top, v = 1 at the top edge); both wrap.
TexelFootprint texel_footprint(float u, float v, int width, int height);

class TexelShader {
  public:
    /// Keeps a reference to `model`, which must outlive the shader.
    explicit TexelShader(const TensorTexture& model, const TexelShaderOptions& options = {});

    const TensorTexture& model() const { return model_; }
    int channels() const { return model_.channels; }

    /// Per-thread working memory for shade().
    struct Scratch {
        std::vector<float> a, b, w, blend;
    };

    /// Mip levels: level 0 is the model's texture, each next one half its size.
    int levels() const { return int(levels_.size()); }

    /// The model's value at (u, v) (tiles) for local view and light directions (unit
    /// vectors in the texture frame), channels() values into out, looked up in the mip
    /// level nearest `lod` = log2(pixel footprint in level-0 texels). Either direction at
    /// or below the horizon gives black.
    void shade(float u, float v, const Eigen::Vector3f& view, const Eigen::Vector3f& light,
               float* out, Scratch& scratch, float lod = 0) const;

    /// The light mode contracted for one local light direction: per texel, Rv values per
    /// channel. Costs one pass over the basis; then shade(LightContraction) is Rl× cheaper.
    struct LightContraction {
        bool dark = false;          ///< the light is below the horizon
        std::vector<float> values;  ///< texel-major: texel, channel, view factor
    };
    LightContraction contract_light(const Eigen::Vector3f& light) const;
    /// The same into `out`, reusing its memory (fresh pages for every frame cost more
    /// than the contraction itself).
    void contract_light(const Eigen::Vector3f& light, LightContraction& out) const;
    void shade(const LightContraction& light, float u, float v, const Eigen::Vector3f& view,
               float* out, Scratch& scratch, float lod = 0) const;

    /// The same value computed the naive way (level 0), as a reference: barycentric weights
    /// found in the triangulations for this pixel, coefficients as Synthesizer makes them,
    /// and the basis read image-major (one basis image after another).
    void shade_reference(float u, float v, const Eigen::Vector3f& view,
                         const Eigen::Vector3f& light, float* out) const;

  private:
    struct MipLevel {
        int width, height;
        size_t first;  ///< index of its texel (0, 0) in the concatenated levels
    };
    /// out[c] = (bilinear blend at (u, v) in the level nearest lod of data's per-texel rows,
    /// `length` per channel) · x.
    void shade_texels(const float* data, size_t length, float u, float v, float lod, const float* x,
                      float* out, Scratch& s) const;

    const TensorTexture& model_;
    Synthesizer synth_;
    HemisphereTable view_table_, light_table_;
    int rv_ = 0, rl_ = 0, m_ = 0;
    std::vector<MipLevel> levels_;
    // Texel-major, all levels one after another: texel, channel, light factor, view factor.
    std::vector<float> texels_;
};

}  // namespace btf
