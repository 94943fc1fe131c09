#include "rig/schedule_check.h"

#include <fmt/format.h>

#include "core/error.h"

namespace btf {

namespace {

const SampleDirection* find_direction(const std::vector<SampleDirection>& list, int id) {
    for (const auto& d : list)
        if (d.id == id) return &d;
    return nullptr;
}

/// "", or what is wrong with one direction of a step.
std::string direction_problem(const char* what, const Direction& reached, const Direction& pair,
                              double tolerance_deg) {
    double off = reached.angle_to(pair).degrees().value;
    if (off <= tolerance_deg) return "";
    return fmt::format("its axes point the {} at {}, {:.2f} deg from its pair's {}", what,
                       reached.to_string(), off, pair.to_string());
}

}  // namespace

std::vector<std::string> schedule_problems(const Schedule& s, double tolerance_deg) {
    std::vector<std::string> out;
    for (size_t i = 0; i < s.steps.size(); ++i) {
        const ScheduleStep& st = s.steps[i];
        std::string where = fmt::format("steps[{}] (view {}, light {})", i, st.view, st.light);
        const SampleDirection* view = find_direction(s.sampling.views, st.view);
        const SampleDirection* light = find_direction(s.sampling.lights, st.light);
        if (!view || !light) {
            out.push_back(where + ": not a pair of the sampling");
            continue;
        }
        ViewLight reached;
        try {
            reached = forward_kinematics(s.rig, st.axes);
        } catch (const Error& e) {
            out.push_back(fmt::format("{}: its axes give no direction: {}", where, e.what()));
            continue;
        }
        for (const std::string& p :
             {direction_problem("camera", reached.view, view->direction, tolerance_deg),
              direction_problem("light", reached.light, light->direction, tolerance_deg)})
            if (!p.empty()) out.push_back(where + ": " + p);
        if (auto why = separation_problem(s.rig, reached))
            out.push_back(fmt::format("{}: {}", where, *why));
    }
    return out;
}

void check_schedule(const Schedule& schedule, const std::string& source) {
    std::vector<std::string> problems = schedule_problems(schedule);
    if (problems.empty()) return;
    std::string more =
        problems.size() > 1 ? fmt::format(" (and {} more)", problems.size() - 1) : "";
    throw InputError(source, fmt::format("{}{}; plan it again (btf plan) rather than edit it",
                                         problems.front(), more));
}

}  // namespace btf
