// InterpolationWeights: a direction's interpolated value as a short weighted sum of samples,
// the common currency of the interpolation schemes (ring_interpolation.h, interpolation.h).
#pragma once

#include <array>

namespace btf {

/// Up to kCapacity samples and their weights (summing to 1; non-negative for the
/// triangulation, possibly slightly negative for the cubic ring scheme).
struct InterpolationWeights {
    static constexpr int kCapacity = 32;
    std::array<int, kCapacity> index{};
    std::array<double, kCapacity> weight{};
    int count = 0;

    /// Adds `w` to sample i's weight (merging repeats); throws btf::Error past capacity.
    void add(int i, double w);
    /// Drops zero weights (samples that do not contribute).
    void prune();
};

}  // namespace btf
