#include "rig/schedule.h"

#include <fmt/format.h>

#include <cmath>
#include <numeric>
#include <set>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/direction_list_yaml.h"
#include "core/error.h"
#include "core/yaml_fields.h"
#include "core/yaml_text.h"
#include "rig/planner.h"

namespace btf {

namespace {

constexpr const char* kFormat = "btfkit.schedule/1";

/// A time as schedule.yaml holds it: to the millisecond.
double rounded_seconds(double s) {
    return std::round(s * 1e3) / 1e3;
}

Schedule make_schedule(const PlanProblem& problem, const Sampling& sampling,
                       std::span<const int> order, const BranchChoice& choice, PlanOrder how) {
    Schedule s;
    s.rig = problem.rig;
    s.sampling = sampling;
    s.excluded = problem.excluded;
    s.order = std::string(plan_order_name(how));
    for (size_t k = 0; k < order.size(); ++k) {
        const PlanNode& node = problem.nodes[order[k]];
        s.moves_s += choice.move_s[k];
        s.steps.push_back({node.view, node.light, node.branches[choice.branch[k]], choice.move_s[k],
                           s.moves_s + double(k + 1) * s.rig.capture_s()});
    }
    s.total_s = s.moves_s + double(s.steps.size()) * s.rig.capture_s();
    return s;
}

void emit_directions(std::string& out, const char* key, const std::vector<SampleDirection>& dirs) {
    out += fmt::format("  {}:\n", key);
    for (const auto& d : dirs)
        out += fmt::format("    - {{id: {}, theta_deg: {}, phi_deg: {}}}\n", d.id,
                           yaml_angle(d.direction.theta_deg().value),
                           yaml_angle(d.direction.phi_deg().value));
}

}  // namespace

std::string_view plan_order_name(PlanOrder order) {
    return order == PlanOrder::Naive ? "naive" : "optimized";
}

PlanOrder parse_plan_order(const std::string& text, const std::string& where) {
    if (text == "optimized") return PlanOrder::Optimized;
    if (text == "naive") return PlanOrder::Naive;
    throw InputError(where, fmt::format("'{}' is not an order (optimized, naive)", text));
}

Schedule plan_schedule(const RigModel& rig, const Sampling& sampling, PlanOptions options) {
    PlanProblem problem = make_plan_problem(rig, sampling, options.ik);
    std::vector<int> naive(problem.nodes.size());
    std::iota(naive.begin(), naive.end(), 0);
    if (options.order == PlanOrder::Naive)
        return make_schedule(problem, sampling, naive, greedy_branches(problem, naive),
                             PlanOrder::Naive);
    // Order on one turn of the turntable (see one_turn_problem), then let the exact branch
    // choice over all branches improve on it.
    const AxisSpec& tt = rig.axis(Axis::Turntable);
    PlanProblem one_turn = one_turn_problem(problem, 0.5 * (tt.min_deg + tt.max_deg) - 180);
    NodeCosts costs(one_turn);
    OrderSearchOptions search;
    search.seed = options.seed;
    search.cancel = options.cancel;
    std::vector<int> order = optimize_order(one_turn, costs, search);
    return make_schedule(problem, sampling, order, best_branches(problem, order),
                         PlanOrder::Optimized);
}

std::string schedule_to_yaml(const Schedule& s) {
    // Angles to 1e-6 degree and times to the millisecond: what they mean, not 17 digits. The
    // totals and each step's cumulative time t_s (to the end of its capture) add up the
    // rounded move times, so the file is consistent with itself.
    const auto deg = yaml_angle;
    std::string out;
    out += fmt::format("format: {}\n", kFormat);
    out += fmt::format("order: {}\n", s.order.empty() ? "optimized" : s.order);
    out += "sampling:\n";
    out += fmt::format("  name: {}\n", yaml_quoted(s.sampling.name));
    emit_directions(out, "views", s.sampling.views);
    emit_directions(out, "lights", s.sampling.lights);
    out += "rig:\n" + rig_to_yaml(s.rig, "  ");
    out += s.steps.empty() ? "steps: []\n" : "steps:\n";
    double moves = 0;
    for (size_t i = 0; i < s.steps.size(); ++i) {
        const ScheduleStep& st = s.steps[i];
        const double move = rounded_seconds(st.move_s);
        moves += move;
        out += fmt::format(
            "  - {{view: {}, light: {}, axes: {{turntable: {}, camera_tilt: {}, light_azimuth: {}, "
            "light_tilt: {}}}, move_s: {}, t_s: {}}}\n",
            st.view, st.light, deg(st.axes[Axis::Turntable]), deg(st.axes[Axis::CameraTilt]),
            deg(st.axes[Axis::LightAzimuth]), deg(st.axes[Axis::LightTilt]), yaml_seconds(move),
            yaml_seconds(moves + double(i + 1) * s.rig.capture_s()));
    }
    out += s.excluded.empty() ? "excluded: []\n" : "excluded:\n";
    for (const ExcludedPair& e : s.excluded)
        out += fmt::format("  - {{view: {}, light: {}, reason: {}}}\n", e.view, e.light,
                           yaml_quoted(e.reason));
    out += fmt::format(
        "estimate: {{moves_s: {}, total_s: {}, captures: {}}}\n", yaml_seconds(moves),
        yaml_seconds(moves + double(s.steps.size()) * s.rig.capture_s()), s.steps.size());
    return out;
}

void write_schedule(const std::filesystem::path& path, const Schedule& schedule) {
    write_file_atomically(path, schedule_to_yaml(schedule));
}

namespace {

Sampling sampling_from_yaml(YamlMap& doc) {
    YamlMap m = doc.map("sampling");
    Sampling sampling;
    sampling.name = m.required<std::string>("name");
    sampling.views = read_direction_list(m, "views", {"theta_deg", "phi_deg"});
    sampling.lights = read_direction_list(m, "lights", {"theta_deg", "phi_deg"});
    if (sampling.pair_count() > kMaxSamplingPairs)
        m.fail("lights",
               fmt::format("{} views x {} lights is more than {} pairs", sampling.views.size(),
                           sampling.lights.size(), kMaxSamplingPairs));
    m.finish();
    return sampling;
}

/// Steps and excluded pairs name valid ids, each pair at most once.
class PairCheck {
  public:
    explicit PairCheck(const Sampling& s)
        : views_(int(s.views.size())), lights_(int(s.lights.size())) {}
    void operator()(YamlMap& m, int view, int light) {
        if (view < 0 || view >= views_)
            m.fail("view", fmt::format("{} is not a view id (0..{})", view, views_ - 1));
        if (light < 0 || light >= lights_)
            m.fail("light", fmt::format("{} is not a light id (0..{})", light, lights_ - 1));
        if (!seen_.insert({view, light}).second)
            m.fail("view", fmt::format("pair (view {}, light {}) appears twice", view, light));
    }

  private:
    int views_, lights_;
    std::set<std::pair<int, int>> seen_;
};

YAML::Node list_child(YamlMap& doc, const std::string& key) {
    YAML::Node list = doc.child(key);
    if (!list.IsSequence())
        throw InputError(yaml_where(doc.source(), list),
                         fmt::format("key '{}': expected a list", key));
    return list;
}

/// One step; `elapsed` is the time to the end of the previous step's capture.
ScheduleStep step_from_yaml(YamlMap& m, const RigModel& rig, PairCheck& check_pair,
                            double elapsed) {
    ScheduleStep st;
    st.view = m.required<int>("view");
    st.light = m.required<int>("light");
    check_pair(m, st.view, st.light);
    YamlMap axes = m.map("axes");
    for (Axis a : kAllAxes) {
        std::string key(axis_name(a));
        st.axes[a] = axes.required<double>(key);
        const AxisSpec& spec = rig.axis(a);
        if (!spec.contains(st.axes[a], 1e-6))
            axes.fail(key, fmt::format("{} is outside the rig's limits [{}, {}]", st.axes[a],
                                       spec.min_deg, spec.max_deg));
    }
    axes.finish();
    // A day per move: far beyond any rig, small enough that every time stays printable.
    st.move_s = m.number("move_s", 0, 86400);
    // Older schedules have no t_s; written ones round it to the millisecond.
    const double t = elapsed + st.move_s + rig.capture_s();
    st.t_s = m.optional<double>("t_s", t);
    if (std::abs(st.t_s - t) > 1.5e-3)
        m.fail("t_s", fmt::format("{} but the steps up to here take {}", st.t_s, t));
    m.finish();
    return st;
}

void steps_from_yaml(YamlMap& doc, Schedule& s, PairCheck& check_pair) {
    const YAML::Node steps = list_child(doc, "steps");
    for (size_t i = 0; i < steps.size(); ++i) {
        YamlMap m(steps[i], doc.source(), fmt::format("steps[{}]", i));
        s.steps.push_back(
            step_from_yaml(m, s.rig, check_pair, s.steps.empty() ? 0 : s.steps.back().t_s));
        s.moves_s += s.steps.back().move_s;
    }
}

void excluded_from_yaml(YamlMap& doc, Schedule& s, PairCheck& check_pair) {
    const YAML::Node excluded = list_child(doc, "excluded");
    for (size_t i = 0; i < excluded.size(); ++i) {
        YamlMap m(excluded[i], doc.source(), fmt::format("excluded[{}]", i));
        ExcludedPair e;
        e.view = m.required<int>("view");
        e.light = m.required<int>("light");
        check_pair(m, e.view, e.light);
        e.reason = m.required<std::string>("reason");
        m.finish();
        s.excluded.push_back(e);
    }
}

void estimate_from_yaml(YamlMap& doc, Schedule& s) {
    YamlMap estimate = doc.map("estimate");
    double moves = estimate.number("moves_s", 0, 1e12);
    s.total_s = estimate.number("total_s", 0, 1e12);
    int captures = estimate.optional<int>("captures", int(s.steps.size()));
    if (captures != int(s.steps.size()))
        estimate.fail("captures",
                      fmt::format("{} but the schedule has {} steps", captures, s.steps.size()));
    if (std::abs(moves - s.moves_s) > 1e-6 * std::max(1.0, moves))
        estimate.fail("moves_s",
                      fmt::format("{} differs from the steps' sum {}", moves, s.moves_s));
    estimate.finish();
    s.moves_s = moves;
}

Schedule schedule_from_yaml(const YAML::Node& node, const std::string& source) {
    YamlMap doc(node, source, "");
    std::string format = doc.required<std::string>("format");
    if (format != kFormat) doc.fail("format", fmt::format("'{}' is not {}", format, kFormat));
    Schedule s;
    s.order = doc.optional<std::string>("order", "optimized");
    if (s.order != "optimized" && s.order != "naive")
        doc.fail("order", fmt::format("'{}' is not an order (optimized, naive)", s.order));
    s.sampling = sampling_from_yaml(doc);
    s.rig = rig_from_yaml(doc.child("rig"), source, "rig");
    PairCheck check_pair(s.sampling);
    steps_from_yaml(doc, s, check_pair);
    excluded_from_yaml(doc, s, check_pair);
    estimate_from_yaml(doc, s);
    doc.finish();
    return s;
}

}  // namespace

Schedule parse_schedule_yaml(const std::string& text, const std::string& source) {
    return schedule_from_yaml(load_yaml_string(text, source), source);
}

Schedule read_schedule(const std::filesystem::path& path) {
    return schedule_from_yaml(load_yaml_file(path), path.string());
}

std::string schedule_summary(const Schedule& s, std::optional<double> naive_total_s) {
    size_t separation = 0;
    for (const auto& e : s.excluded)
        separation += e.reason.find("minimum separation") != std::string::npos;
    std::string out =
        fmt::format("sampling {} ({} views x {} lights) on rig {}, {} order\n", s.sampling.name,
                    s.sampling.views.size(), s.sampling.lights.size(), s.rig.name, s.order);
    out += fmt::format("  pairs requested  {}\n", s.sampling.pair_count());
    out += fmt::format("  pairs scheduled  {}\n", s.steps.size());
    out += fmt::format(
        "  pairs excluded   {} ({} below the minimum separation of {} deg, {} unreachable)\n",
        s.excluded.size(), separation, s.rig.min_separation_deg, s.excluded.size() - separation);
    double captures = double(s.steps.size()) * s.rig.capture_s();
    out +=
        fmt::format("  estimated total  {} ({:.1f} s: moves {:.1f} s + settle/exposure {:.1f} s)\n",
                    format_hms(s.total_s), s.total_s, s.moves_s, captures);
    if (naive_total_s)
        out += fmt::format("  naive order      {} ({:.1f} s, {:.2f}x the planned total)\n",
                           format_hms(*naive_total_s), *naive_total_s,
                           s.total_s > 0 ? *naive_total_s / s.total_s : 1.0);
    return out;
}

}  // namespace btf
