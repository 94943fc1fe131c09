// Heightfield: a periodic height grid with per-texel reflectance, the geometry and material
// the simulator renders. Lengths are in texels: vertex (i, j) sits above base-plane point
// (i, j), texel (i, j) is the cell [i, i+1] x [j, j+1], and both repeat with the tile size.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace btf {

using Rgb = std::array<float, 3>;

/// A glossy microfacet (GGX) lobe added on top of the Lambertian base of a texel.
struct GlossyLobe {
    Rgb f0{0.04f, 0.04f, 0.04f};  ///< reflectance at normal incidence (Schlick Fresnel)
    float alpha = 0.3f;           ///< GGX roughness (alpha = roughness²)
};

class Heightfield {
  public:
    Heightfield() = default;
    /// A flat field of `width` x `height` texels at height 0 with grey albedo `albedo`.
    Heightfield(int width, int height, float albedo = 0.8f);

    int width() const { return width_; }
    int height() const { return height_; }

    /// Height of vertex (i, j); indices wrap around the tile.
    float& height_at(int i, int j) { return heights_[index(i, j)]; }
    float height_at(int i, int j) const { return heights_[index(i, j)]; }
    /// Lambertian albedo of texel (i, j); indices wrap.
    Rgb& albedo_at(int i, int j) { return albedo_[index(i, j)]; }
    const Rgb& albedo_at(int i, int j) const { return albedo_[index(i, j)]; }
    /// Index into lobes() + 1 of texel (i, j)'s glossy lobe, 0 for none; indices wrap.
    uint8_t& lobe_at(int i, int j) { return lobe_[index(i, j)]; }
    uint8_t lobe_at(int i, int j) const { return lobe_[index(i, j)]; }

    /// The texel under a point of the tile, x in [0, width], y in [0, height] (the far edges
    /// belong to the first texel of the next tile), as an index for the *_of() accessors.
    size_t cell_of(float x, float y) const {
        int i = int(x), j = int(y);
        i = i >= width_ ? i - width_ : (i < 0 ? 0 : i);
        j = j >= height_ ? j - height_ : (j < 0 ? 0 : j);
        return size_t(j) * size_t(width_) + size_t(i);
    }
    const Rgb& albedo_of(size_t cell) const { return albedo_[cell]; }
    uint8_t lobe_of(size_t cell) const { return lobe_[cell]; }

    /// Registers a glossy lobe and returns its id for lobe_at() (at most 255 lobes).
    uint8_t add_lobe(const GlossyLobe& lobe);
    /// The lobe of id `id` (1-based, as stored by lobe_at()).
    const GlossyLobe& lobe(uint8_t id) const { return lobes_[id - 1u]; }
    const std::vector<GlossyLobe>& lobes() const { return lobes_; }

    const std::vector<float>& heights() const { return heights_; }
    float min_height() const;
    float max_height() const;

    /// Wraps an index into [0, n).
    static int wrap(int i, int n) {
        int r = i % n;
        return r < 0 ? r + n : r;
    }
    size_t index(int i, int j) const {
        return size_t(wrap(j, height_)) * size_t(width_) + size_t(wrap(i, width_));
    }

  private:
    int width_ = 0, height_ = 0;
    std::vector<float> heights_;
    std::vector<Rgb> albedo_;
    std::vector<uint8_t> lobe_;
    std::vector<GlossyLobe> lobes_;
};

}  // namespace btf
