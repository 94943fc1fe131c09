// The operations behind `btf rig status|home|goto`: each connects a RigDriver, does one thing
// and describes the result in words, so the CLI stays a thin shell and tests can call them.
#pragma once

#include <optional>
#include <string>

#include "core/direction.h"
#include "rig/kinematics.h"
#include "rig/rig_driver.h"

namespace btf {

/// The inverse-kinematics branch that is quickest to reach from `from`, if any.
std::optional<AxisPositions> cheapest_branch(const RigModel& rig, const AxisPositions& from,
                                             const ViewLight& target);

/// Connects every controller (settings mismatches are reported, not refused) and describes
/// firmware, state, trust, settings and axis positions, one line each.
std::string rig_status(RigDriver& driver);

/// Homes every controller and describes the positions reached.
std::string rig_home(RigDriver& driver);

struct GotoReport {
    AxisPositions from, to, reached;
    ViewLight achieved;      ///< forward kinematics of the reached axes
    double estimated_s = 0;  ///< coordinated-move estimate
    double view_error_deg = 0, light_error_deg = 0;
    std::string describe() const;
};

/// Moves the rig so that camera and light look along `target` (cheapest branch). Throws
/// InputError when no branch reaches the pair within the limits.
GotoReport rig_goto(RigDriver& driver, const ViewLight& target);

}  // namespace btf
