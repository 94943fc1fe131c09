// Conversion of float arrays to and from IEEE half floats (binary16, round to nearest even),
// with F16C instructions where the CPU has them (chosen at run time; portable otherwise).
#pragma once

#include <cstddef>
#include <cstdint>

namespace btf {

/// out[i] = half(in[i]); returns whether every value converted exactly.
bool floats_to_halves(const float* in, uint16_t* out, size_t n);
/// out[i] = float(in[i]).
void halves_to_floats(const uint16_t* in, float* out, size_t n);

}  // namespace btf
