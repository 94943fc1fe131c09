// Interpolation over the sampled directions: a Delaunay triangulation of the sample
// directions (built in the azimuthal equidistant projection about the normal, used with
// great-circle edges) and spherical barycentric weights — exact at the samples, continuous
// between them; directions outside the sampled cap take the weights of the nearest point
// on the cap's boundary.
#pragma once

#include <array>
#include <vector>

#include "core/direction.h"

namespace btf {

/// Up to three samples and their weights (non-negative, summing to 1).
struct InterpolationWeights {
    std::array<int, 3> index{0, 0, 0};
    std::array<double, 3> weight{0, 0, 0};
    int count = 0;
};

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

}  // namespace btf
