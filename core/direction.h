// Direction: a unit vector in the sample (texture) frame pointing away from the surface,
// built from and reporting spherical angles. x right, y up in the texture, z the normal;
// theta from +z, phi from +x towards +y (DESIGN.md conventions).
#pragma once

#include <cmath>
#include <string>

#include "core/angle.h"

namespace btf {

/// A unit vector. Constructing from non-unit components normalises them.
class Direction {
  public:
    /// The surface normal (theta = 0, phi = 0).
    Direction() = default;
    /// From Cartesian components; throws btf::Error on a zero or non-finite vector.
    Direction(double x, double y, double z);

    /// From spherical angles (theta from +z, phi from +x towards +y).
    static Direction from_spherical(Radians theta, Radians phi);
    static Direction from_spherical(Degrees theta, Degrees phi) {
        return from_spherical(theta.radians(), phi.radians());
    }

    double x() const { return x_; }
    double y() const { return y_; }
    double z() const { return z_; }

    double cos_theta() const { return z_; }
    Radians theta() const;
    /// Azimuth in [0, 2 pi); exactly 0 at the pole (theta = 0), by convention.
    Radians phi() const;
    Degrees theta_deg() const { return theta().degrees(); }
    Degrees phi_deg() const { return phi().degrees(); }

    double dot(const Direction& o) const { return x_ * o.x_ + y_ * o.y_ + z_ * o.z_; }
    /// Angle between two directions, accurate also for nearly parallel ones.
    Radians angle_to(const Direction& o) const;
    /// True at or above the horizon (z >= 0).
    bool in_upper_hemisphere() const { return z_ >= 0; }

    /// "theta=30.0 phi=120.0" (degrees), for messages.
    std::string to_string() const;

  private:
    double x_ = 0, y_ = 0, z_ = 1;
};

/// pbrt's SphericalDirection(sin theta, cos theta, phi).
inline Direction spherical_direction(double sin_theta, double cos_theta, Radians phi) {
    return Direction(sin_theta * std::cos(phi.value), sin_theta * std::sin(phi.value), cos_theta);
}

}  // namespace btf
