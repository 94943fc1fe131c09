// The motion-time model: rest-to-rest coordinated straight-line moves in axis space as
// GRBL executes G0/G1 (one block, trapezoidal or triangular speed profile), used by the
// planner for estimates and by the simulated controller for its timing. Pure functions.
#pragma once

#include <span>

namespace btf {

/// Limits of one axis in its own units (degrees here): rate per second, acceleration per s².
struct AxisDynamics {
    double max_rate = 0;  ///< units/s
    double accel = 0;     ///< units/s²
};

/// A rest-to-rest speed profile along a path of length `distance`: accelerate at `accel`
/// to `peak_rate`, cruise, decelerate at `accel` (peak_rate < nominal rate: a triangle).
struct TrapezoidProfile {
    double distance = 0;
    double peak_rate = 0;
    double accel = 0;
    double t_accel = 0;   ///< duration of each ramp
    double t_cruise = 0;  ///< duration at peak_rate
    double duration() const { return 2 * t_accel + t_cruise; }
    /// Distance travelled after `t` seconds, clamped to [0, distance].
    double distance_at(double t) const;
};

/// The profile for a path of `distance` at nominal `rate` and `accel` (both > 0).
TrapezoidProfile trapezoid_profile(double distance, double rate, double accel);

/// Path rate and acceleration for a coordinated move: an axis moving a fraction u of the
/// path length allows rate <= max_rate/u and acceleration <= accel/u; the smallest wins.
struct PathLimits {
    double length = 0;  ///< Euclidean length of the move in axis space
    double rate = 0;
    double accel = 0;
};
PathLimits coordinated_limits(std::span<const double> delta, std::span<const AxisDynamics> axes);

/// The coordinated profile of a move by `delta` (per-axis displacement).
TrapezoidProfile coordinated_profile(std::span<const double> delta,
                                     std::span<const AxisDynamics> axes);

/// Duration in seconds of the coordinated move by `delta` (0 for no motion).
double coordinated_move_time(std::span<const double> delta, std::span<const AxisDynamics> axes);

}  // namespace btf
