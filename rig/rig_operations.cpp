#include "rig/rig_operations.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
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
        if (std::string why = alarm_explanation(*c); !why.empty()) out += "  " + why + "\n";
        auto mismatches = c->check_settings();
        if (mismatches.empty()) out += "  settings match the rig\n";
        for (const auto& m : mismatches) out += "  settings mismatch: " + m.describe() + "\n";
        if (!mismatches.empty())
            out += "  (btf rig configure writes the rig file's settings to the controller)\n";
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
        "moved {} -> {} (estimated {:.2f} s, took {:.2f} s)\nview  {} (off by {:.3f} deg)\nlight "
        "{} "
        "(off by {:.3f} deg)\n",
        to_string(from), to_string(reached), estimated_s, took_s, achieved.view.to_string(),
        view_error_deg, achieved.light.to_string(), light_error_deg);
}

GotoReport rig_goto(RigDriver& driver, const ViewLight& target) {
    // Safety first: never drive camera and lamp onto each other, whatever the limits allow.
    if (auto why = separation_problem(driver.rig(), target))
        throw InputError("goto",
                         fmt::format("refusing view {} with light {}: {}", target.view.to_string(),
                                     target.light.to_string(), *why));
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
    auto t0 = std::chrono::steady_clock::now();
    driver.move_to(r.to);
    r.took_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    r.reached = driver.position();
    r.achieved = forward_kinematics(driver.rig(), r.reached);
    r.view_error_deg = r.achieved.view.angle_to(target.view).degrees().value;
    r.light_error_deg = r.achieved.light.angle_to(target.light).degrees().value;
    return r;
}

std::string alarm_explanation(const GrblController& c) {
    if (c.state() != ControllerState::Alarm) return "";
    int code = c.last_alarm();
    if (code == 0) {
        if (c.homing().enabled)
            return "Alarm: locked since power-up or a reset until homed (GRBL's homing lock): "
                   "btf rig home; btf rig unlock clears it without homing (positions then stay "
                   "untrusted)";
        return "Alarm (no alarm code seen since connecting): btf rig unlock, then btf rig home";
    }
    std::string what = fmt::format("Alarm after ALARM:{} ({})", code, grbl_alarm_text(code));
    switch (code) {
        case 1:
            return what +
                   ": an axis is on a limit switch: btf rig unlock, jog it off the "
                   "switch (btf rig jog), then btf rig home";
        case 2:
            return what +
                   ": a target lay outside the travel; the position is kept: btf rig "
                   "unlock is safe (check the rig file's ranges)";
        case 6:
        case 7:
        case 8:
        case 9:
            return what +
                   ": check the home switches, their wiring and $23-$27, then btf rig "
                   "home";
        default:
            return what + ": the position is lost: btf rig home";
    }
}

std::string rig_unlock(RigDriver& driver) {
    std::string out;
    for (GrblController* c : driver.controllers()) {
        if (c->state() == ControllerState::Disconnected) c->connect();
        const std::string& name = c->config().name;
        if (c->state() != ControllerState::Alarm) {
            out += fmt::format("{}: not in Alarm ({}); nothing to unlock\n", name,
                               controller_state_name(c->state()));
            continue;
        }
        out += fmt::format("{}: {}\n", name, alarm_explanation(*c));
        int code = c->last_alarm();
        // GRBL blocks everything but a reset after a hard or soft limit ("Reset to continue").
        if (code == 1 || code == 2) {
            c->soft_reset();
            out += fmt::format("{}: soft reset (GRBL needs one after a limit alarm)\n", name);
        }
        GrblReply r = c->send_line("$X");
        std::string said;
        for (const auto& l : r.body)
            if (auto f = parse_feedback(l); f && f->tag == "MSG") said = f->body;
        c->query_status();
        out +=
            fmt::format("{}: unlocked ($X{}); state {}; positions {}\n", name,
                        said.empty() ? "" : ": " + said, controller_state_name(c->state()),
                        c->positions_trusted() ? "trusted" : "not trusted: home before capturing");
    }
    return out;
}

std::string rig_jog(RigDriver& driver, Axis axis, double delta_deg, double feed_deg_per_min) {
    const RigModel& rig = driver.rig();
    const AxisSpec& spec = rig.axis(axis);
    if (!std::isfinite(delta_deg))
        throw InputError("jog", fmt::format("{} deg is not a distance", delta_deg));
    AxisPositions from = driver.position();
    AxisPositions to = from;
    to[axis] = from[axis] + delta_deg;
    if (!spec.contains(to[axis]))
        throw InputError("jog",
                         fmt::format("refusing: {} would go to {:.3f} deg, outside its range "
                                     "[{:g}, {:g}]",
                                     axis_name(axis), to[axis], spec.min_deg, spec.max_deg));
    // Closer than the minimum is refused unless the jog moves them apart (at home, with both
    // arms near the pole, they may start closer than that).
    ViewLight pair_to = forward_kinematics(rig, to);
    if (auto why = separation_problem(rig, pair_to);
        why && separation_deg(pair_to) < separation_deg(forward_kinematics(rig, from)) - 1e-6)
        throw InputError("jog", fmt::format("refusing: {} to {:.3f} deg would put {}",
                                            axis_name(axis), to[axis], *why));
    double feed = feed_deg_per_min > 0 ? feed_deg_per_min : spec.max_rate_deg_per_min / 4;
    driver.controller_of(axis).jog(spec.letter, to[axis], feed);
    AxisPositions reached = driver.position();
    ViewLight vl = forward_kinematics(rig, reached);
    return fmt::format(
        "jogged {} {:+.3f} deg at {:.0f} deg/min: {:.3f} -> {:.3f} deg\nview  "
        "{}\nlight {}\n",
        axis_name(axis), delta_deg, feed, from[axis], reached[axis], vl.view.to_string(),
        vl.light.to_string());
}

std::string ConfigurePlan::describe() const {
    if (mismatches.empty()) return fmt::format("{}: settings match the rig file\n", controller);
    std::string out =
        fmt::format("{}: {} setting(s) differ from the rig file:\n", controller, mismatches.size());
    for (const auto& m : mismatches) out += "  " + m.describe() + "\n";
    if (!lines.empty()) out += "  would write: " + fmt::format("{}", fmt::join(lines, " ")) + "\n";
    for (const auto& u : unfixable) out += "  cannot fix: " + u + "\n";
    return out;
}

std::vector<ConfigurePlan> plan_configure(RigDriver& driver) {
    std::vector<ConfigurePlan> plans;
    for (GrblController* c : driver.controllers()) {
        if (c->state() == ControllerState::Disconnected) c->connect();
        ConfigurePlan p;
        p.controller = c->config().name;
        p.mismatches = c->check_settings();
        std::vector<std::string> first, rest, last;
        bool soft_on = false;
        for (const auto& m : p.mismatches)
            if (m.expected.number == 20) soft_on = m.expected.value != 0;
        for (const auto& m : p.mismatches) {
            if (!m.reported) {
                p.unfixable.push_back(m.describe() +
                                      " (the board has no such setting: fewer "
                                      "axes or another firmware?)");
                continue;
            }
            std::string line = setting_line(m);
            int n = m.expected.number;
            if ((n == 22 && soft_on) || (n == 20 && !soft_on))
                first.push_back(line);
            else if (n == 20)
                last.push_back(line);
            else
                rest.push_back(line);
        }
        for (auto* v : {&first, &rest, &last}) p.lines.insert(p.lines.end(), v->begin(), v->end());
        plans.push_back(std::move(p));
    }
    return plans;
}

std::string apply_configure(RigDriver& driver, const std::vector<ConfigurePlan>& plans) {
    std::string out;
    std::vector<std::string> still;
    for (const ConfigurePlan& p : plans) {
        if (p.lines.empty()) continue;
        for (GrblController* c : driver.controllers()) {
            if (c->config().name != p.controller) continue;
            c->write_settings(p.lines);
            out += fmt::format("{}: wrote {}\n", p.controller, fmt::join(p.lines, " "));
            // A board whose homing or limits changed is reset, as after a power-up: GRBL
            // then locks itself until homed instead of trusting a position nobody homed.
            bool homing_changed = false;
            for (const auto& m : p.mismatches)
                homing_changed |= m.expected.number >= 20 && m.expected.number <= 49;
            if (homing_changed) {
                c->soft_reset();
                out += fmt::format("{}: soft reset (homing or limits changed): {}\n", p.controller,
                                   controller_state_name(c->state()));
                // GRBL 1.1 reports no homed state and locks itself only at power-up: until
                // it is homed, a later connect could take its position for a homed one.
                if (!c->homing().cycles_mask && c->state() != ControllerState::Alarm)
                    out += fmt::format(
                        "{}: WARNING: GRBL 1.1 locks itself until homed only at power-up: "
                        "home it now (btf rig home) or power-cycle it before anything moves\n",
                        p.controller);
            }
            for (const auto& m : c->check_settings())
                still.push_back(fmt::format("{}: {}", p.controller, m.describe()));
        }
    }
    if (!still.empty())
        throw Error(
            fmt::format("settings still differ after writing them: {}", fmt::join(still, "; ")));
    out += "every controller's settings match the rig file";
    bool homing_changed = false;
    for (const ConfigurePlan& p : plans)
        for (const auto& m : p.mismatches)
            homing_changed |= m.expected.number >= 20 && m.expected.number <= 49;
    if (homing_changed) out += "; homing or limits changed: btf rig home before moving";
    return out + "\n";
}

std::string watch_line(RigDriver& driver) {
    std::string out;
    const RigModel& rig = driver.rig();
    for (GrblController* c : driver.controllers()) {
        GrblStatus st = c->query_status();
        std::map<char, double> p = c->position();
        out += fmt::format("{}{} {:<5}", out.empty() ? "" : "  |  ", c->config().name,
                           grbl_state_name(st.state));
        if (st.substate >= 0) out += fmt::format(":{}", st.substate);
        for (Axis a : kAllAxes) {
            const AxisSpec& s = rig.axis(a);
            if (s.controller != c->config().name) continue;
            out += fmt::format(" {} {:8.3f}", axis_name(a), p[s.letter]);
        }
        if (!st.accessories.empty()) out += " A:" + st.accessories;
        if (!st.pins.empty()) out += " Pn:" + st.pins;
    }
    return out;
}

}  // namespace btf
