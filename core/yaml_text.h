// Small helpers for writing YAML text by hand (schedule and rig files stay compact and
// readable, one step per line) while keeping scalars exact and safely quoted.
#pragma once

#include <string>

namespace btf {

/// A string as a double-quoted YAML scalar, escaped.
std::string yaml_quoted(const std::string& s);

/// A double in the shortest form that reads back to the same value ("0.25", "3600").
std::string yaml_number(double v);

/// An angle in degrees rounded to 1e-9 degree, so trigonometric round-off does not show
/// (14.999999999999998 -> "15").
std::string yaml_angle(double deg);

}  // namespace btf
