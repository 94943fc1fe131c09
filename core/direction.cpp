#include "core/direction.h"

#include <fmt/format.h>

#include <numbers>

#include "core/error.h"

namespace btf {

namespace {
// Below this polar angle the azimuth is meaningless and reported as 0.
constexpr double kPoleEpsilon = 1e-12;
}  // namespace

Direction::Direction(double x, double y, double z) {
    double n = std::sqrt(x * x + y * y + z * z);
    if (!(n > 0) || !std::isfinite(n))
        throw Error(fmt::format("invalid direction ({}, {}, {})", x, y, z));
    x_ = x / n;
    y_ = y / n;
    z_ = z / n;
}

Direction Direction::from_spherical(Radians theta, Radians phi) {
    double st = std::sin(theta.value), ct = std::cos(theta.value);
    return spherical_direction(st, ct, phi);
}

Radians Direction::theta() const {
    return Radians(std::atan2(std::hypot(x_, y_), z_));
}

Radians Direction::phi() const {
    if (std::hypot(x_, y_) < kPoleEpsilon) return Radians(0);
    double p = std::atan2(y_, x_);
    if (p < 0) p += 2 * std::numbers::pi;
    if (p >= 2 * std::numbers::pi) p = 0;
    return Radians(p);
}

Radians Direction::angle_to(const Direction& o) const {
    // atan2(|a x b|, a.b) keeps full precision near 0 and pi, unlike acos.
    double cx = y_ * o.z_ - z_ * o.y_;
    double cy = z_ * o.x_ - x_ * o.z_;
    double cz = x_ * o.y_ - y_ * o.x_;
    return Radians(std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), dot(o)));
}

std::string Direction::to_string() const {
    return fmt::format("theta={:.2f} phi={:.2f}", theta_deg().value, phi_deg().value);
}

}  // namespace btf
