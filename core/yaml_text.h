// Small helpers for writing YAML text by hand (schedule and rig files stay compact and
// readable, one step per line) with safely quoted strings and numbers rounded to what they
// mean, not to 17 digits.
#pragma once

#include <string>

namespace btf {

/// A string as a double-quoted YAML scalar, escaped.
std::string yaml_quoted(const std::string& s);

/// A double in the shortest form that reads back to the same value ("0.25", "3600").
std::string yaml_number(double v);

/// `v` rounded to `decimals` places, without trailing zeros: yaml_fixed(1.23456, 3) is
/// "1.235", yaml_fixed(2.5, 3) "2.5", and never "-0".
std::string yaml_fixed(double v, int decimals);

/// An angle in degrees to 1e-6 degree (far finer than any rig or sampling resolves), so
/// trigonometric round-off does not show: 14.999999999999998 -> "15".
std::string yaml_angle(double deg);

/// A time in seconds to the millisecond.
std::string yaml_seconds(double s);

}  // namespace btf
