// Strong angle types: degrees in files and on the command line, radians inside.
#pragma once

#include <cmath>
#include <numbers>

namespace btf {

struct Radians;

/// An angle in degrees. Converts to Radians only explicitly.
struct Degrees {
    double value = 0;
    constexpr Degrees() = default;
    constexpr explicit Degrees(double v) : value(v) {}
    constexpr Radians radians() const;
    friend constexpr auto operator<=>(Degrees, Degrees) = default;
    constexpr Degrees operator-() const { return Degrees(-value); }
    constexpr Degrees operator+(Degrees o) const { return Degrees(value + o.value); }
    constexpr Degrees operator-(Degrees o) const { return Degrees(value - o.value); }
};

/// An angle in radians.
struct Radians {
    double value = 0;
    constexpr Radians() = default;
    constexpr explicit Radians(double v) : value(v) {}
    constexpr Degrees degrees() const { return Degrees(value * 180.0 / std::numbers::pi); }
    friend constexpr auto operator<=>(Radians, Radians) = default;
};

constexpr Radians Degrees::radians() const {
    return Radians(value * std::numbers::pi / 180.0);
}

/// Wraps an angle in degrees into [0, 360).
inline double wrap_degrees_360(double deg) {
    double r = std::fmod(deg, 360.0);
    if (r < 0) r += 360.0;
    if (r >= 360.0) r -= 360.0;
    return r;
}

/// Wraps an angle in degrees into (-180, 180].
inline double wrap_degrees_180(double deg) {
    double r = wrap_degrees_360(deg);
    return r > 180.0 ? r - 360.0 : r;
}

}  // namespace btf
