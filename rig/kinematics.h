// arm4 kinematics: which axis positions put the camera and the light at a given pair of
// sample-frame directions (inverse, every branch inside the limits), and where a set of
// axis positions puts them (forward). Pure functions (DESIGN.md "Default rig").
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "rig/rig_model.h"

namespace btf {

/// A target for every axis, in degrees, indexed by Axis.
struct AxisPositions {
    std::array<double, kAxisCount> deg{};
    double& operator[](Axis a) { return deg[size_t(a)]; }
    double operator[](Axis a) const { return deg[size_t(a)]; }
    friend bool operator==(const AxisPositions&, const AxisPositions&) = default;
};

/// The rig's home position (every axis at its `home`).
AxisPositions home_positions(const RigModel& rig);

/// Per-axis displacement `to - from`, for coordinated_move_time.
std::array<double, kAxisCount> axis_delta(const AxisPositions& from, const AxisPositions& to);

/// Duration of the coordinated rest-to-rest move between two positions on this rig.
double move_time(const RigModel& rig, const AxisPositions& from, const AxisPositions& to);

/// A camera (view) direction and a light direction in the sample frame.
struct ViewLight {
    Direction view, light;
};

/// Where the axes put the camera and the light, in the sample frame. A negative tilt puts
/// the camera (light) on the far side of the turntable axis.
ViewLight forward_kinematics(const RigModel& rig, const AxisPositions& axes);

/// How a free axis (turntable at theta_v = 0, light azimuth at theta_l = 0) is offered to
/// the planner: as candidate values at multiples of `free_step_deg` inside its limits (the
/// planner picks the cheapest). 7.5 degrees holds every azimuth of the built-in samplings.
struct IkOptions {
    double free_step_deg = 7.5;
};

/// Every axis configuration inside the limits that realises `target`: the turntable at each
/// of tau, tau +- 360 in range, a light azimuth at each equivalent angle in range, and a
/// tilt of either sign where the limits allow. Empty when the pair is unreachable.
std::vector<AxisPositions> inverse_kinematics(const RigModel& rig, const ViewLight& target,
                                              const IkOptions& options = {});

/// True when a direction is at the pole (theta ~ 0), where its azimuth is free.
bool at_pole(const Direction& d);

/// The angle between camera and light directions (degrees).
double separation_deg(const ViewLight& pair);

/// Why camera and light are too close for the rig ("camera and light 3.00 deg apart, below
/// the rig's minimum separation of 6 deg"), or nullopt when they are far enough apart: the
/// one rule the planner excludes pairs by and `btf rig goto`/`jog` refuse targets by.
std::optional<std::string> separation_problem(const RigModel& rig, const ViewLight& pair);

/// "turntable=... camera_tilt=... light_azimuth=... light_tilt=..." for messages.
std::string to_string(const AxisPositions& p);

}  // namespace btf
