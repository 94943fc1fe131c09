// The capture schedule: the rig, the sampling, and the (view, light) pairs in execution
// order with every axis target and the estimated move time; plus the pairs left out and
// why. schedule.yaml (format btfkit.schedule/1) is self-contained: drivers need nothing else.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/cancel.h"
#include "core/sampling.h"
#include "rig/kinematics.h"
#include "rig/rig_model.h"

namespace btf {

/// One capture: the pair, where every axis goes, and the move there from the previous step
/// (the first step from home).
struct ScheduleStep {
    int view = 0, light = 0;
    AxisPositions axes;
    double move_s = 0;
    double t_s = 0;  ///< estimated time from the start to the end of this step's capture
};

/// A pair of the sampling that is not captured, with a human-readable reason.
struct ExcludedPair {
    int view = 0, light = 0;
    std::string reason;
};

struct Schedule {
    RigModel rig;
    Sampling sampling;
    std::vector<ScheduleStep> steps;
    std::vector<ExcludedPair> excluded;
    double moves_s = 0;  ///< sum of the steps' move_s
    double total_s = 0;  ///< moves_s + (settle_s + exposure_s) per step
    std::string order;   ///< how the steps were ordered: "optimized" or "naive"
};

/// How plan_schedule orders the pairs.
enum class PlanOrder { Optimized, Naive };

struct PlanOptions {
    PlanOrder order = PlanOrder::Optimized;
    uint64_t seed = 1;  ///< the optimizer's random perturbations (deterministic)
    IkOptions ik;       ///< candidates for free axes
    /// Asked during the order search; when it says stop, planning throws btf::Cancelled.
    CancelCheck cancel;
};

/// "optimized" / "naive"; parse_plan_order throws InputError(where, ...) for anything else.
std::string_view plan_order_name(PlanOrder order);
PlanOrder parse_plan_order(const std::string& text, const std::string& where);

/// Plans the capture of every feasible pair of `sampling` on `rig` (rig/planner.cpp).
Schedule plan_schedule(const RigModel& rig, const Sampling& sampling, PlanOptions options = {});

/// Writes schedule.yaml atomically: angles to 1e-6 degree, times to the millisecond, each
/// step with its cumulative time t_s.
void write_schedule(const std::filesystem::path& path, const Schedule& schedule);
/// The schedule as YAML text.
std::string schedule_to_yaml(const Schedule& schedule);

/// Reads schedule.yaml strictly (unknown/missing keys, ids, limits, duplicate pairs and
/// totals are checked): InputError "file:line: key 'steps[3].view': ...".
Schedule read_schedule(const std::filesystem::path& path);
Schedule parse_schedule_yaml(const std::string& text, const std::string& source);

/// The human summary `btf plan` prints: pairs requested / scheduled / excluded (by reason),
/// the estimated total time, and the naive order's total when given.
std::string schedule_summary(const Schedule& schedule, std::optional<double> naive_total_s = {});

}  // namespace btf
