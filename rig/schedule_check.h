// The consistency of a schedule with itself, checked before any motion and by `btf dataset
// verify`: every step's axis targets, through the forward kinematics, must point the camera
// and the light where its pair's directions are (a step within the limits that points
// elsewhere is wrong but plausible: it would be captured and recorded as its pair), and keep
// them the rig's minimum separation apart.
#pragma once

#include <string>
#include <vector>

#include "rig/schedule.h"

namespace btf {

/// How far (degrees) a step's directions may be from its pair's: the planner's targets are
/// exact, and schedule.yaml keeps angles to 1e-6 degree.
inline constexpr double kScheduleToleranceDeg = 0.01;

/// One line per inconsistent step, "steps[7] (view 3, light 2): its axes point the light at
/// theta=10.00 phi=90.00, 35.00 deg from its pair's theta=45.00 phi=90.00"; empty when
/// every step is right.
std::vector<std::string> schedule_problems(const Schedule& schedule,
                                           double tolerance_deg = kScheduleToleranceDeg);

/// Throws InputError("<source>: steps[N] ...: ...") naming the first problem (and how many
/// more there are) unless the schedule is consistent.
void check_schedule(const Schedule& schedule, const std::string& source);

}  // namespace btf
