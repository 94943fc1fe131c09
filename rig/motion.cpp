#include "rig/motion.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace btf {

double TrapezoidProfile::distance_at(double t) const {
    if (t <= 0 || distance <= 0) return 0;
    if (t >= duration()) return distance;
    double ramp = 0.5 * accel * t_accel * t_accel;
    if (t < t_accel) return 0.5 * accel * t * t;
    if (t < t_accel + t_cruise) return ramp + peak_rate * (t - t_accel);
    double td = duration() - t;  // time left on the final ramp
    return distance - 0.5 * accel * td * td;
}

TrapezoidProfile trapezoid_profile(double distance, double rate, double accel) {
    // Rates and accelerations come from rig files and controller settings: say which is wrong.
    if (!std::isfinite(distance))
        throw InputError("move", fmt::format("distance {} is not a finite number", distance));
    if (!(rate > 0))
        throw InputError("move", fmt::format("rate {} must be a positive number (check the axes' "
                                             "max_rate_deg_per_min)",
                                             rate));
    if (!(accel > 0))
        throw InputError("move", fmt::format("acceleration {} must be a positive number (check the "
                                             "axes' accel_deg_per_s2)",
                                             accel));
    TrapezoidProfile p;
    p.distance = std::max(distance, 0.0);
    p.accel = accel;
    if (p.distance == 0) return p;
    // Distance needed to reach the nominal rate and stop again: rate²/accel.
    if (p.distance >= rate * rate / accel) {
        p.peak_rate = rate;
        p.t_accel = rate / accel;
        p.t_cruise = (p.distance - rate * rate / accel) / rate;
    } else {
        p.peak_rate = std::sqrt(p.distance * accel);
        p.t_accel = p.peak_rate / accel;
        p.t_cruise = 0;
    }
    return p;
}

PathLimits coordinated_limits(std::span<const double> delta, std::span<const AxisDynamics> axes) {
    if (delta.size() != axes.size())
        throw Error(fmt::format("coordinated move: {} displacements for {} axes", delta.size(),
                                axes.size()));
    for (double d : delta)
        if (!std::isfinite(d))
            throw InputError("move", fmt::format("axis displacement {} is not a finite number", d));
    PathLimits l;
    double sq = 0;
    for (double d : delta) sq += d * d;
    l.length = std::sqrt(sq);
    l.rate = std::numeric_limits<double>::infinity();
    l.accel = std::numeric_limits<double>::infinity();
    if (l.length == 0) return l;
    for (size_t i = 0; i < delta.size(); ++i) {
        double u = std::abs(delta[i]) / l.length;
        if (u == 0) continue;
        l.rate = std::min(l.rate, axes[i].max_rate / u);
        l.accel = std::min(l.accel, axes[i].accel / u);
    }
    return l;
}

TrapezoidProfile coordinated_profile(std::span<const double> delta,
                                     std::span<const AxisDynamics> axes) {
    PathLimits l = coordinated_limits(delta, axes);
    if (l.length == 0) return TrapezoidProfile{};
    return trapezoid_profile(l.length, l.rate, l.accel);
}

double coordinated_move_time(std::span<const double> delta, std::span<const AxisDynamics> axes) {
    return coordinated_profile(delta, axes).duration();
}

}  // namespace btf
