// Parsing of the fitting commands' option values ("12,8,40" ranks, "30,120" directions),
// with errors that name the option and the value.
#pragma once

#include <string>

#include "core/direction.h"
#include "fitting/tucker.h"

namespace btf {

/// "V,L" or "V,L,P" (positive integers) → ranks; InputError naming `option` otherwise.
TuckerRanks parse_ranks(const std::string& text, const std::string& option = "--ranks");

/// "THETA,PHI" in degrees (θ in [0, 90]) → a direction; InputError naming `option`.
Direction parse_direction(const std::string& text, const std::string& option);

}  // namespace btf
