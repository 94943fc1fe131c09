// Interpolation over the sampled directions. DirectionInterpolator picks the scheme: the
// cubic ring scheme (ring_interpolation.h) for samplings made of rings of constant θ, else
// a Delaunay triangulation of the sample directions (built in the azimuthal equidistant
// projection about the normal, used with great-circle edges) with spherical barycentric
// weights — exact at the samples, continuous between them; there, directions outside the
// sampled cap take the weights of the nearest point on the cap's boundary.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "fitting/interpolation_weights.h"
#include "fitting/ring_interpolation.h"

namespace btf {

class SphericalTriangulation {
  public:
    /// Throws btf::InputError if two samples coincide or a sample is below the horizon.
    explicit SphericalTriangulation(std::vector<Direction> samples);

    size_t size() const { return samples_.size(); }
    const std::vector<Direction>& samples() const { return samples_; }
    /// Triangles as sample indices, counter-clockwise seen from above.
    const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
    /// Edges on the boundary of the sampled cap, as sample index pairs.
    const std::vector<std::array<int, 2>>& boundary() const { return boundary_; }

    /// Interpolation weights for any direction.
    InterpolationWeights weights(const Direction& d) const;

  private:
    InterpolationWeights nearest_on_boundary(const Direction& d) const;

    std::vector<Direction> samples_;
    std::vector<std::array<int, 3>> triangles_;
    std::vector<std::array<int, 2>> boundary_;
    std::vector<std::array<double, 9>> inverse_;  // per triangle: [a b c]⁻¹, row-major
};

/// Delaunay triangulation of 2D points (Bowyer–Watson), counter-clockwise triangles.
std::vector<std::array<int, 3>> delaunay_2d(const std::vector<std::array<double, 2>>& points);

/// Which interpolation a DirectionInterpolator uses: Auto picks Rings where the samples
/// form rings (RingInterpolation::from_samples), else Triangulation. RingsLinear: the rings'
/// linear order (never negative weights).
enum class InterpolationScheme { Auto, Rings, Triangulation, RingsLinear };

/// The schemes and what happens outside the sampled cap, for --help texts.
inline constexpr const char* kInterpolationHelp =
    "How directions between the samples are interpolated: auto (rings where the samples "
    "are rings of constant theta, else triangulation), rings (cubic across rings in theta, "
    "periodic cubic along each ring in phi), rings-linear (linear across rings and along "
    "each ring: no overshoot), triangulation (barycentric on a Delaunay mesh). "
    "Outside the sampled cap: beyond the outermost ring the value of that ring at the same "
    "phi (rings), the nearest point of the cap's boundary (triangulation); radiance is "
    "clamped at zero";

/// "auto", "rings", "triangulation", "rings-linear"; parse_interpolation_scheme throws InputError
/// naming `option` for anything else.
std::string interpolation_scheme_name(InterpolationScheme s);
InterpolationScheme parse_interpolation_scheme(const std::string& text, const std::string& option);

/// The interpolation of values given at sample directions, with the scheme chosen for them.
class DirectionInterpolator {
  public:
    /// Throws btf::InputError if two samples coincide, a sample is below the horizon, or
    /// Rings is asked for samples that are not rings.
    explicit DirectionInterpolator(std::vector<Direction> samples,
                                   InterpolationScheme scheme = InterpolationScheme::Auto);

    /// Rings, RingsLinear or Triangulation: the scheme in use.
    InterpolationScheme scheme() const { return scheme_; }
    size_t size() const { return triangulation_.size(); }
    const std::vector<Direction>& samples() const { return triangulation_.samples(); }
    const SphericalTriangulation& triangulation() const { return triangulation_; }
    /// The ring structure (only when scheme() is Rings).
    const std::optional<RingInterpolation>& rings() const { return rings_; }

    InterpolationWeights weights(const Direction& d) const {
        return rings_ ? rings_->weights(d) : triangulation_.weights(d);
    }

  private:
    SphericalTriangulation triangulation_;
    std::optional<RingInterpolation> rings_;
    InterpolationScheme scheme_ = InterpolationScheme::Triangulation;
};

}  // namespace btf
