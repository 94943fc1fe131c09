#include "rig/rig_operations.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

namespace btf {

std::optional<AxisPositions> cheapest_branch(const RigModel& rig, const AxisPositions& from,
                                             const ViewLight& target) {
    std::optional<AxisPositions> best;
    double best_t = std::numeric_limits<double>::infinity();
    for (const AxisPositions& p : inverse_kinematics(rig, target)) {
        double t = move_time(rig, from, p);
        if (t < best_t) best_t = t, best = p;
    }
    return best;
}

namespace {

std::string axis_lines(const RigModel& rig, const AxisPositions& p) {
    std::string s;
    for (Axis a : kAllAxes) {
        const AxisSpec& spec = rig.axis(a);
        s += fmt::format("  {:<14} {:>9.3f} deg  ({} {}, range [{:g}, {:g}])\n", axis_name(a), p[a],
                         spec.controller, spec.letter, spec.min_deg, spec.max_deg);
    }
    return s;
}

}  // namespace

std::string rig_status(RigDriver& driver) {
    std::string out;
    for (GrblController* c : driver.controllers()) {
        c->connect();
        const auto& b = c->banner();
        out +=
            fmt::format("controller {} at {}: {} {}{}, state {}, positions {}\n", c->config().name,
                        c->config().address, b ? b->firmware : "GRBL", b ? b->version : "",
                        c->version_info().empty() ? "" : " [" + c->version_info() + "]",
                        controller_state_name(c->state()),
                        c->positions_trusted() ? "trusted" : "not trusted (home first)");
        auto mismatches = c->check_settings();
        if (mismatches.empty()) out += "  settings match the rig\n";
        for (const auto& m : mismatches) out += "  settings mismatch: " + m.describe() + "\n";
    }
    out += axis_lines(driver.rig(), driver.position());
    return out;
}

std::string rig_home(RigDriver& driver) {
    driver.connect();
    driver.home();
    return "homed\n" + axis_lines(driver.rig(), driver.position());
}

std::string GotoReport::describe() const {
    return fmt::format(
        "moved {} -> {} (estimated {:.2f} s)\nview  {} (off by {:.3f} deg)\nlight {} (off by "
        "{:.3f} deg)\n",
        to_string(from), to_string(reached), estimated_s, achieved.view.to_string(), view_error_deg,
        achieved.light.to_string(), light_error_deg);
}

GotoReport rig_goto(RigDriver& driver, const ViewLight& target) {
    GotoReport r;
    r.from = driver.position();
    auto branch = cheapest_branch(driver.rig(), r.from, target);
    if (!branch)
        throw InputError("goto",
                         fmt::format("no axis positions of rig '{}' reach view {} with light {} "
                                     "(limits or the {:g} deg minimum separation)",
                                     driver.rig().name, target.view.to_string(),
                                     target.light.to_string(), driver.rig().min_separation_deg));
    r.to = *branch;
    r.estimated_s = move_time(driver.rig(), r.from, r.to);
    driver.move_to(r.to);
    r.reached = driver.position();
    r.achieved = forward_kinematics(driver.rig(), r.reached);
    r.view_error_deg = r.achieved.view.angle_to(target.view).degrees().value;
    r.light_error_deg = r.achieved.light.angle_to(target.light).degrees().value;
    return r;
}

}  // namespace btf
