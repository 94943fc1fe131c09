#include "rig/rig_model.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/yaml_fields.h"
#include "core/yaml_text.h"

namespace btf {

namespace {

constexpr std::array<std::string_view, kAxisCount> kAxisNames = {"turntable", "camera_tilt",
                                                                 "light_azimuth", "light_tilt"};

// The built-in arm4 rig, exactly as documented (interfaces.md, DESIGN.md).
constexpr const char* kArm4Yaml = R"(name: arm4
kinematics: arm4
camera_azimuth_deg: 0
min_separation_deg: 6
settle_s: 0.25
exposure_s: 0.1
axes:
  turntable:     {min: -360, max: 360, max_rate_deg_per_min: 3600, accel_deg_per_s2: 90, home: 0, controller: main, letter: X, steps_per_deg: 80}
  camera_tilt:   {min: 0, max: 80, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: 0, controller: main, letter: Y, steps_per_deg: 80}
  light_azimuth: {min: 0, max: 360, max_rate_deg_per_min: 2400, accel_deg_per_s2: 60, home: 0, controller: main, letter: Z, steps_per_deg: 80}
  light_tilt:    {min: 0, max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: 0, controller: main, letter: A, steps_per_deg: 80}
controllers:
  main: {address: /dev/ttyUSB0, baud: 115200, trigger: coolant, trigger_pulse_s: 0.05}
)";

constexpr std::array<std::pair<TriggerKind, std::string_view>, 3> kTriggerNames = {
    {{TriggerKind::None, "none"}, {TriggerKind::Coolant, "coolant"}, {TriggerKind::Aux, "aux"}}};

double non_negative(YamlMap& m, const std::string& key) {
    double v = m.required<double>(key);
    if (v < 0) m.fail(key, fmt::format("{} must not be negative", v));
    return v;
}

double positive(YamlMap& m, const std::string& key) {
    double v = m.required<double>(key);
    if (!(v > 0)) m.fail(key, fmt::format("{} must be positive", v));
    return v;
}

AxisSpec parse_axis(YamlMap& m) {
    AxisSpec a;
    a.min_deg = m.required<double>("min");
    a.max_deg = m.required<double>("max");
    if (!(a.min_deg < a.max_deg))
        m.fail("max", fmt::format("max ({}) must be greater than min ({})", a.max_deg, a.min_deg));
    a.max_rate_deg_per_min = positive(m, "max_rate_deg_per_min");
    a.accel_deg_per_s2 = positive(m, "accel_deg_per_s2");
    a.home_deg = m.required<double>("home");
    if (!a.contains(a.home_deg, 0))
        m.fail("home", fmt::format("{} is outside [{}, {}]", a.home_deg, a.min_deg, a.max_deg));
    a.controller = m.required<std::string>("controller");
    std::string letter = m.required<std::string>("letter");
    if (letter.size() != 1 || std::string_view("XYZABC").find(letter[0]) == std::string_view::npos)
        m.fail("letter", fmt::format("'{}' is not one of X Y Z A B C", letter));
    a.letter = letter[0];
    a.steps_per_deg = positive(m, "steps_per_deg");
    m.finish();
    return a;
}

ControllerSpec parse_controller(YamlMap& m, std::string name) {
    ControllerSpec c;
    c.name = std::move(name);
    c.address = m.required<std::string>("address");
    if (c.address.empty()) m.fail("address", "must not be empty");
    c.baud = m.optional<int>("baud", c.baud);
    if (c.baud <= 0) m.fail("baud", fmt::format("{} must be positive", c.baud));
    std::string trigger = m.optional<std::string>("trigger", "none");
    auto kind = trigger_kind_from_name(trigger);
    if (!kind) m.fail("trigger", fmt::format("'{}' is not one of none, coolant, aux", trigger));
    c.trigger = *kind;
    c.trigger_pin = m.optional<int>("trigger_pin", c.trigger_pin);
    if (c.trigger_pin < 0)
        m.fail("trigger_pin", fmt::format("{} must not be negative", c.trigger_pin));
    c.trigger_pulse_s = m.optional<double>("trigger_pulse_s", c.trigger_pulse_s);
    if (!(c.trigger_pulse_s > 0))
        m.fail("trigger_pulse_s", fmt::format("{} must be positive", c.trigger_pulse_s));
    m.finish();
    return c;
}

}  // namespace

std::string_view axis_name(Axis a) {
    return kAxisNames[size_t(a)];
}

std::optional<Axis> axis_from_name(std::string_view name) {
    for (Axis a : kAllAxes)
        if (axis_name(a) == name) return a;
    return std::nullopt;
}

std::string_view trigger_kind_name(TriggerKind k) {
    for (auto [kind, name] : kTriggerNames)
        if (kind == k) return name;
    return "none";
}

std::optional<TriggerKind> trigger_kind_from_name(std::string_view name) {
    for (auto [kind, n] : kTriggerNames)
        if (n == name) return kind;
    return std::nullopt;
}

const ControllerSpec* RigModel::controller(std::string_view n) const {
    for (const auto& c : controllers)
        if (c.name == n) return &c;
    return nullptr;
}

std::array<AxisDynamics, kAxisCount> RigModel::dynamics() const {
    std::array<AxisDynamics, kAxisCount> d;
    for (Axis a : kAllAxes) d[size_t(a)] = axis(a).dynamics();
    return d;
}

std::vector<std::string> rig_preset_names() {
    return {"arm4"};
}

RigModel rig_from_yaml(const YAML::Node& node, const std::string& source, const std::string& path) {
    YamlMap doc(node, source, path);
    RigModel rig;
    rig.name = doc.required<std::string>("name");
    rig.kinematics = doc.required<std::string>("kinematics");
    if (rig.kinematics != "arm4")
        doc.fail("kinematics",
                 fmt::format("'{}' is not a known kinematics (known: arm4)", rig.kinematics));
    rig.camera_azimuth_deg = doc.required<double>("camera_azimuth_deg");
    rig.min_separation_deg = non_negative(doc, "min_separation_deg");
    rig.settle_s = non_negative(doc, "settle_s");
    rig.exposure_s = non_negative(doc, "exposure_s");

    // Controllers first, so an axis can be checked against them.
    YamlMap controllers = doc.map("controllers");
    if (controllers.keys().empty()) doc.fail("controllers", "at least one controller is needed");
    for (const std::string& name : controllers.keys()) {
        YamlMap c = controllers.map(name);
        rig.controllers.push_back(parse_controller(c, name));
    }
    controllers.finish();

    YamlMap axes = doc.map("axes");
    std::set<std::pair<std::string, char>> letters;
    for (Axis a : kAllAxes) {
        std::string key(axis_name(a));
        YamlMap m = axes.map(key);
        rig.axis(a) = parse_axis(m);
        const AxisSpec& spec = rig.axis(a);
        if (!rig.controller(spec.controller)) {
            std::vector<std::string> names;
            for (const auto& c : rig.controllers) names.push_back(c.name);
            m.fail("controller", fmt::format("'{}' is not a controller (known: {})",
                                             spec.controller, fmt::join(names, ", ")));
        }
        if (!letters.insert({spec.controller, spec.letter}).second)
            m.fail("letter", fmt::format("letter {} is used twice on controller '{}'", spec.letter,
                                         spec.controller));
    }
    axes.finish();
    doc.finish();
    return rig;
}

std::string_view builtin_rig_yaml(const std::string& name) {
    if (name == "arm4") return kArm4Yaml;
    throw InputError("rig '" + name + "'", "not a built-in rig (known: arm4)");
}

RigModel load_rig(const std::string& name_or_file) {
    if (name_or_file == "arm4") {
        std::string source = "<built-in arm4>";
        return rig_from_yaml(load_yaml_string(std::string(kArm4Yaml), source), source, "");
    }
    if (!std::filesystem::is_regular_file(name_or_file))
        throw InputError("rig '" + name_or_file + "'",
                         "neither a built-in rig (arm4) nor a readable file");
    return rig_from_yaml(load_yaml_file(name_or_file), name_or_file, "");
}

std::string rig_to_yaml(const RigModel& rig, const std::string& indent) {
    auto n = yaml_number;
    std::string out;
    auto line = [&](const std::string& s) { out += indent + s + "\n"; };
    line("name: " + yaml_quoted(rig.name));
    line("kinematics: " + yaml_quoted(rig.kinematics));
    line("camera_azimuth_deg: " + n(rig.camera_azimuth_deg));
    line("min_separation_deg: " + n(rig.min_separation_deg));
    line("settle_s: " + n(rig.settle_s));
    line("exposure_s: " + n(rig.exposure_s));
    line("axes:");
    for (Axis a : kAllAxes) {
        const AxisSpec& s = rig.axis(a);
        line(
            fmt::format("  {}: {{min: {}, max: {}, max_rate_deg_per_min: {}, accel_deg_per_s2: {}, "
                        "home: {}, controller: {}, letter: {}, steps_per_deg: {}}}",
                        axis_name(a), n(s.min_deg), n(s.max_deg), n(s.max_rate_deg_per_min),
                        n(s.accel_deg_per_s2), n(s.home_deg), yaml_quoted(s.controller), s.letter,
                        n(s.steps_per_deg)));
    }
    line("controllers:");
    for (const ControllerSpec& c : rig.controllers)
        line(
            fmt::format("  {}: {{address: {}, baud: {}, trigger: {}, trigger_pin: {}, "
                        "trigger_pulse_s: {}}}",
                        yaml_quoted(c.name), yaml_quoted(c.address), c.baud, trigger_kind_name(c.trigger),
                        c.trigger_pin, n(c.trigger_pulse_s)));
    return out;
}

}  // namespace btf
