#include "simulator/sensor.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "simulator/random.h"

namespace btf {

namespace {
/// Poisson variate: exact (multiplication method) for small means, normal beyond.
double poisson(Rng& rng, double mean) {
    if (mean <= 0) return 0;
    if (mean > 64) return std::max(0.0, std::round(mean + std::sqrt(mean) * rng.normal()));
    double limit = std::exp(-mean), p = rng.uniform_double();
    int k = 0;
    while (p > limit) {
        p *= rng.uniform_double();
        ++k;
    }
    return k;
}
}  // namespace

void validate(const SensorModel& s) {
    if (!(s.exposure > 0) || !std::isfinite(s.exposure))
        throw InputError("sensor exposure",
                         fmt::format("{} must be a positive number", s.exposure));
    if (!(s.full_well_electrons >= 1) || !std::isfinite(s.full_well_electrons))
        throw InputError("sensor full well",
                         fmt::format("{} must be at least 1 electron", s.full_well_electrons));
    if (!(s.read_noise_electrons >= 0) || !std::isfinite(s.read_noise_electrons))
        throw InputError("sensor read noise",
                         fmt::format("{} must be >= 0", s.read_noise_electrons));
    if (s.bits < 0 || s.bits > 24)
        throw InputError("sensor bits", fmt::format("{} must lie in [0, 24]", s.bits));
}

void apply_sensor(Image& image, const SensorModel& s, uint64_t seed) {
    validate(s);
    const double to_electrons = s.exposure * s.full_well_electrons;
    const double levels = s.bits > 0 ? std::ldexp(1.0, s.bits) - 1 : 0;
    float* v = image.data();
    for (size_t i = 0; i < image.size(); ++i) {
        Rng rng(hash_combine(seed, i));
        double e = poisson(rng, std::max(0.0, double(v[i])) * to_electrons);
        if (s.read_noise_electrons > 0) e += s.read_noise_electrons * rng.normal();
        e = std::clamp(e, 0.0, s.full_well_electrons);
        if (levels > 0)
            e = std::round(e / s.full_well_electrons * levels) / levels * s.full_well_electrons;
        v[i] = float(e / to_electrons);
    }
}

}  // namespace btf
