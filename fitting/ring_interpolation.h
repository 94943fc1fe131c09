// Interpolation over samplings made of rings of constant polar angle (the built-in presets,
// UBO/Bonn sets): along each ring piecewise cubic (four-point Lagrange) and periodic in φ,
// across the rings piecewise cubic in θ (quadratic in the outermost interval of a set of
// two rings off the pole), the value at (θ, φ) being the θ-cubic through the
// rings' values at φ. Weights are linear in the samples (a few, some slightly negative),
// exact at the samples, exact for cubics in θ and φ, and continuous across ring boundaries,
// at φ = 0/360° and at the pole. The pole is a node in θ (the pole sample, or without one
// the first two rings' means extrapolated in θ²), with the first ring mirrored through it
// (θ → −θ, φ → φ + 180°) as the node before it. Directions beyond the outermost ring take
// that ring's value at their azimuth (clamped in θ). The linear order instead interpolates
// linearly along each ring in φ and linearly in θ between neighbouring nodes: weights never
// negative, so no overshoot at shadow edges, but only exact for linear functions.
#pragma once

#include <optional>
#include <vector>

#include "core/direction.h"
#include "fitting/interpolation_weights.h"

namespace btf {

class RingInterpolation {
  public:
    /// One ring: its polar angle and its samples in order of increasing azimuth.
    struct Ring {
        double theta = 0;
        std::vector<double> phi;  ///< radians in [0, 2π), ascending
        std::vector<int> index;   ///< sample ids, parallel to phi
    };

    /// Cubic (four-point) or linear (two-point) pieces in θ and φ.
    enum class Order { Cubic, Linear };

    /// The rings of `samples` when they form rings: samples grouped by θ (within 1e-5 rad),
    /// every ring off the pole holding at least 3 samples, and (without a pole sample) the
    /// first two rings at most 28 together; std::nullopt otherwise.
    static std::optional<RingInterpolation> from_samples(const std::vector<Direction>& samples,
                                                         Order order = Order::Cubic);
    Order order() const { return order_; }

    const std::vector<Ring>& rings() const { return rings_; }
    /// The outermost ring's polar angle: the edge of the sampled cap.
    double outer_theta() const { return rings_.back().theta; }
    /// Weights (summing to 1; cubic weights can be slightly negative) for any direction.
    InterpolationWeights weights(const Direction& d) const;

  private:
    enum class NodeKind { Ring, Mirrored, Pole, MeanPole };
    struct Node {
        double theta;
        int ring;
        NodeKind kind;
    };
    void add_node(const Node& n, double phi, double scale, InterpolationWeights& w) const;
    void add_ring(const Ring& r, double phi, double scale, InterpolationWeights& w) const;

    std::vector<Ring> rings_;
    Order order_ = Order::Cubic;
    std::vector<Node> nodes_;  // θ-spline nodes, ascending; nodes_[1] is the pole
};

/// Lagrange weights at `at` of the polynomial through the first n (<= 4) abscissae x
/// (distinct): exact for polynomials of degree n - 1.
std::array<double, 4> lagrange_weights(const std::array<double, 4>& x, int n, double at);

}  // namespace btf
