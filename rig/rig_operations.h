// The operations behind `btf rig status|home|goto|unlock|jog|configure|watch`: each works on
// a RigDriver, does one thing and describes the result in words, so the CLI stays a thin shell
// and tests can call them.
#pragma once

#include <optional>
#include <string>
#include <vector>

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

/// Why a controller is in Alarm, in words, with what to do (the last ALARM:N, or GRBL's
/// power-up homing lock); "" when it is not in Alarm.
std::string alarm_explanation(const GrblController& c);

/// $X on every connected controller in Alarm, after a soft reset where GRBL needs one (hard
/// and soft limit alarms block everything else): says why each was locked, whether unlocking
/// was safe, and that positions stay untrusted until homing.
std::string rig_unlock(RigDriver& driver);

/// Jogs one axis by `delta_deg` from where it is ($J=), at `feed_deg_per_min` (0: a quarter
/// of its max rate). Refuses (InputError) a target outside the axis' range, and one that
/// brings camera and light closer together while below the rig's minimum separation.
std::string rig_jog(RigDriver& driver, Axis axis, double delta_deg, double feed_deg_per_min = 0);

/// One controller's settings that differ from the rig file, and the lines that fix them in
/// a safe order ($22 before $20 when enabling soft limits, after it when disabling).
struct ConfigurePlan {
    std::string controller;
    std::vector<SettingMismatch> mismatches;
    std::vector<std::string> lines;      ///< "$N=value"
    std::vector<std::string> unfixable;  ///< settings the board does not have
    std::string describe() const;
};
/// Connects every controller (mismatches allowed) and plans its configuration.
std::vector<ConfigurePlan> plan_configure(RigDriver& driver);
/// Writes each plan's lines and checks the settings again; Error if any still differ.
std::string apply_configure(RigDriver& driver, const std::vector<ConfigurePlan>& plans);

/// One line per controller for `btf rig watch`: state, positions in rig degrees, accessories.
std::string watch_line(RigDriver& driver);

struct GotoReport {
    AxisPositions from, to, reached;
    ViewLight achieved;      ///< forward kinematics of the reached axes
    double estimated_s = 0;  ///< coordinated-move estimate
    double took_s = 0;       ///< the move as measured (wall clock, links included)
    double view_error_deg = 0, light_error_deg = 0;
    std::string describe() const;
};

/// Moves the rig so that camera and light look along `target` (cheapest branch). Throws
/// InputError when no branch reaches the pair within the limits.
GotoReport rig_goto(RigDriver& driver, const ViewLight& target);

}  // namespace btf
