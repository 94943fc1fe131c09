// Deterministic random numbers for the simulator: counter-based seeds derived from
// (seed, sample index, texel, sub-sample), so images never depend on thread count or order.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>

namespace btf {

/// SplitMix64 finaliser: a strong 64-bit mix of one value.
constexpr uint64_t mix64(uint64_t x) {
    x += 0x9e3779b97f4a7c15ull;
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
    return x ^ (x >> 31);
}

/// Combines a seed with one more value into a new seed.
constexpr uint64_t hash_combine(uint64_t seed, uint64_t value) {
    return mix64(seed ^ mix64(value + 0x632be59bd9b4e019ull));
}

/// Deterministic per-sample seed: capture `sample_index` of a run seeded with `seed`.
constexpr uint64_t sample_seed(uint64_t seed, uint64_t sample_index) {
    return hash_combine(mix64(seed), sample_index);
}

/// A small fast generator (PCG-XSH-RR 32) started from a 64-bit seed.
class Rng {
  public:
    explicit Rng(uint64_t seed)
        : state_(mix64(seed)), inc_((mix64(seed ^ 0xda3e39cb94b95bdbull) << 1) | 1u) {
        next_u32();
    }

    uint32_t next_u32() {
        uint64_t old = state_;
        state_ = old * 6364136223846793005ull + inc_;
        auto xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        auto rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }
    /// Uniform in [0, 1).
    float uniform() { return float(next_u32() >> 8) * 0x1p-24f; }
    /// Uniform in [0, 1) with double resolution.
    double uniform_double() {
        uint64_t hi = next_u32(), lo = next_u32();
        return double(((hi << 32) | lo) >> 11) * 0x1p-53;
    }
    /// Uniform in [lo, hi).
    double uniform(double lo, double hi) { return lo + (hi - lo) * uniform_double(); }
    /// Standard normal (Box–Muller; one value per call).
    double normal() {
        double u1 = 1.0 - uniform_double();  // (0, 1]
        double u2 = uniform_double();
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }

  private:
    uint64_t state_, inc_;
};

}  // namespace btf
