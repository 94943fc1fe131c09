// SensorModel: an optional camera sensor applied to a rendered radiance image, for
// realistic captures: exposure, photon shot noise, read noise, clipping and quantisation.
#pragma once

#include <cstdint>

#include "core/image.h"

namespace btf {

struct SensorModel {
    /// Radiance 1 times exposure fills the full well.
    double exposure = 1.0;
    double full_well_electrons = 20000;
    /// Gaussian read noise, standard deviation in electrons.
    double read_noise_electrons = 0;
    /// ADC bits; 0 keeps the (noisy) electron count unquantised.
    int bits = 0;
};

/// Replaces each value L by what the sensor reports, scaled back to radiance units:
/// e = Poisson(L * exposure * full_well) + Normal(0, read noise), clipped to [0, full_well],
/// quantised to 2^bits - 1 levels of the full well, divided by exposure * full_well.
/// Deterministic in `seed` (each pixel has its own stream).
void apply_sensor(Image& image, const SensorModel& sensor, uint64_t seed);

/// Throws InputError naming the field for non-physical settings.
void validate(const SensorModel& sensor);

}  // namespace btf
