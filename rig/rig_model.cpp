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
  turntable:     {min: -360, max: 360, max_rate_deg_per_min: 3600, accel_deg_per_s2: 90, home: min, controller: main, letter: X, steps_per_deg: 80}
  camera_tilt:   {min: 0, max: 80, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: Y, steps_per_deg: 80}
  light_azimuth: {min: 0, max: 360, max_rate_deg_per_min: 2400, accel_deg_per_s2: 60, home: min, controller: main, letter: Z, steps_per_deg: 80}
  light_tilt:    {min: 0, max: 85, max_rate_deg_per_min: 1200, accel_deg_per_s2: 40, home: min, controller: main, letter: A, steps_per_deg: 80}
controllers:
  main: {address: /dev/ttyUSB0, baud: 115200, trigger: coolant, trigger_pulse_s: 0.05, homing: true, soft_limits: true, hard_limits: false, homing_pulloff_deg: 1, homing_seek_deg_per_min: 600, homing_feed_deg_per_min: 60}
)";

constexpr std::array<std::pair<TriggerKind, std::string_view>, 3> kTriggerNames = {
    {{TriggerKind::None, "none"}, {TriggerKind::Coolant, "coolant"}, {TriggerKind::Aux, "aux"}}};

// Sane ranges for every number of a rig file. They bound the planner's work (an axis range
// of at most two turns gives at most three branches per axis; rates and accelerations bound
// every move time) and keep every time finite and printable.
constexpr double kMaxAngleDeg = 720;        // axis limits and home, in degrees
constexpr double kMaxAxisRangeDeg = 720;    // max - min: two turns
constexpr double kMinRateDegPerMin = 1;     // slower is a stalled axis
constexpr double kMaxRateDegPerMin = 1e6;   // ~46 turns a second
constexpr double kMinAccelDegPerS2 = 0.01;  // a full range then still takes minutes
constexpr double kMaxAccelDegPerS2 = 1e6;
constexpr double kMaxStepsPerDeg = 1e6;
constexpr double kMaxWaitS = 3600;  // settle, exposure: an hour
constexpr double kMaxTriggerPulseS = 60;
constexpr int kMaxBaud = 100000000;

AxisSpec parse_axis(YamlMap& m) {
    AxisSpec a;
    a.min_deg = m.number("min", -kMaxAngleDeg, kMaxAngleDeg);
    a.max_deg = m.number("max", -kMaxAngleDeg, kMaxAngleDeg);
    if (!(a.min_deg < a.max_deg))
        m.fail("max", fmt::format("max ({}) must be greater than min ({})", a.max_deg, a.min_deg));
    if (a.max_deg - a.min_deg > kMaxAxisRangeDeg)
        m.fail("max", fmt::format("the range [{}, {}] is longer than {} degrees (two turns)",
                                  a.min_deg, a.max_deg, kMaxAxisRangeDeg));
    a.max_rate_deg_per_min = m.number("max_rate_deg_per_min", kMinRateDegPerMin, kMaxRateDegPerMin);
    a.accel_deg_per_s2 = m.number("accel_deg_per_s2", kMinAccelDegPerS2, kMaxAccelDegPerS2);
    // "min" / "max": the home switch at that end (what GRBL's homing and soft limits expect);
    // a number inside the range: a switch part-way (soft limits then cannot be used).
    std::string home = m.required<std::string>("home");
    if (home == "min") {
        a.home_deg = a.min_deg;
    } else if (home == "max") {
        a.home_deg = a.max_deg;
    } else {
        a.home_deg = m.required<double>("home");
        if (!a.contains(a.home_deg, 0))
            m.fail("home", fmt::format("{} is outside [{}, {}] (or give min or max)", a.home_deg,
                                       a.min_deg, a.max_deg));
    }
    a.controller = m.required<std::string>("controller");
    std::string letter = m.required<std::string>("letter");
    if (letter.size() != 1 || std::string_view("XYZABC").find(letter[0]) == std::string_view::npos)
        m.fail("letter", fmt::format("'{}' is not one of X Y Z A B C", letter));
    a.letter = letter[0];
    a.steps_per_deg = m.number("steps_per_deg", 0, kMaxStepsPerDeg);
    if (!(a.steps_per_deg > 0))
        m.fail("steps_per_deg", fmt::format("{} must be positive", a.steps_per_deg));
    m.finish();
    return a;
}

ControllerSpec parse_controller(YamlMap& m, std::string name) {
    ControllerSpec c;
    c.name = std::move(name);
    c.address = m.required<std::string>("address");
    if (c.address.empty()) m.fail("address", "must not be empty");
    c.baud = m.integer_or("baud", c.baud, 1, kMaxBaud);
    std::string trigger = m.optional<std::string>("trigger", "none");
    auto kind = trigger_kind_from_name(trigger);
    if (!kind) m.fail("trigger", fmt::format("'{}' is not one of none, coolant, aux", trigger));
    c.trigger = *kind;
    c.trigger_pin = m.integer_or("trigger_pin", c.trigger_pin, 0, 255);
    c.trigger_pulse_s = m.number_or("trigger_pulse_s", c.trigger_pulse_s, 0, kMaxTriggerPulseS);
    if (!(c.trigger_pulse_s > 0))
        m.fail("trigger_pulse_s", fmt::format("{} must be positive", c.trigger_pulse_s));
    c.homing = m.optional<bool>("homing", c.homing);
    c.soft_limits = m.optional<bool>("soft_limits", c.soft_limits);
    c.hard_limits = m.optional<bool>("hard_limits", c.hard_limits);
    if (c.soft_limits && !c.homing)
        m.fail("soft_limits", "soft limits need homing (GRBL refuses $20=1 with $22=0: error:10)");
    c.homing_pulloff_deg =
        m.number_or("homing_pulloff_deg", c.homing_pulloff_deg, 0, kMaxAxisRangeDeg);
    for (auto [key, field] : {std::pair{"homing_seek_deg_per_min", &c.homing_seek_deg_per_min},
                              std::pair{"homing_feed_deg_per_min", &c.homing_feed_deg_per_min}}) {
        *field = m.number_or(key, *field, kMinRateDegPerMin, kMaxRateDegPerMin);
    }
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

const ControllerSpec& RigModel::require_controller(std::string_view n) const {
    if (const ControllerSpec* c = controller(n)) return *c;
    std::vector<std::string> known;
    for (const auto& c : controllers) known.push_back(c.name);
    throw InputError("controller", fmt::format("rig '{}' has no controller '{}' (known: {})", name,
                                               n, fmt::join(known, ", ")));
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
    rig.camera_azimuth_deg = doc.number("camera_azimuth_deg", -360, 360);
    rig.min_separation_deg = doc.number("min_separation_deg", 0, 180);
    rig.settle_s = doc.number("settle_s", 0, kMaxWaitS);
    rig.exposure_s = doc.number("exposure_s", 0, kMaxWaitS);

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
        const ControllerSpec& board = *rig.controller(spec.controller);
        if (board.soft_limits && !spec.homes_to_min() && !spec.homes_to_max())
            m.fail("home", fmt::format("{:g} is inside the range, but controller '{}' has soft "
                                       "limits, which need the home switch at min or max",
                                       spec.home_deg, board.name));
        if (board.homing && spec.max_deg - spec.min_deg <= board.homing_pulloff_deg)
            m.fail("max",
                   fmt::format("the range ({:g} deg) must be longer than controller '{}'s "
                               "homing pull-off ({:g} deg)",
                               spec.max_deg - spec.min_deg, board.name, board.homing_pulloff_deg));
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

namespace {

/// "min", "max" or the angle: how the rig file spells an axis' home.
std::string home_text(const AxisSpec& s) {
    if (s.homes_to_min()) return "min";
    if (s.homes_to_max()) return "max";
    return yaml_number(s.home_deg);
}

}  // namespace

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
                        n(s.accel_deg_per_s2), home_text(s), yaml_quoted(s.controller), s.letter,
                        n(s.steps_per_deg)));
    }
    line("controllers:");
    for (const ControllerSpec& c : rig.controllers)
        line(fmt::format(
            "  {}: {{address: {}, baud: {}, trigger: {}, trigger_pin: {}, "
            "trigger_pulse_s: {}, homing: {}, soft_limits: {}, hard_limits: {}, "
            "homing_pulloff_deg: {}, homing_seek_deg_per_min: {}, "
            "homing_feed_deg_per_min: {}}}",
            yaml_quoted(c.name), yaml_quoted(c.address), c.baud, trigger_kind_name(c.trigger),
            c.trigger_pin, n(c.trigger_pulse_s), c.homing, c.soft_limits, c.hard_limits,
            n(c.homing_pulloff_deg), n(c.homing_seek_deg_per_min), n(c.homing_feed_deg_per_min)));
    return out;
}

namespace {

/// Writes "key: value" lines with a comment aligned after each.
class CommentedYaml {
  public:
    void comment(const std::string& text) { out_ += "# " + text + "\n"; }
    void key(const std::string& indent, const std::string& key, const std::string& value,
             const std::string& why) {
        std::string line = indent + key + ":" + (value.empty() ? "" : " " + value);
        out_ += fmt::format("{:<35} # {}\n", line, why);
    }
    void blank() { out_ += "\n"; }
    const std::string& text() const { return out_; }

  private:
    std::string out_;
};

constexpr std::array<std::string_view, kAxisCount> kAxisRoles = {
    "sample rotation about its normal (tau): sample azimuth phi faces world azimuth phi + tau",
    "camera elevation: the view's theta",
    "light azimuth in the world (lambda = light phi + tau)",
    "light elevation: the light's theta",
};

void write_rig_header(CommentedYaml& y, const RigModel& rig) {
    y.comment("A btfkit rig file (btf rig show). Angles are in degrees, rates in degrees per");
    y.comment("minute, accelerations in degrees per second squared, times in seconds.");
    y.key("", "name", yaml_quoted(rig.name), "the rig's name, for messages and dataset records");
    y.comment("arm4: a turntable carries the sample, the camera rides an arc at a fixed world");
    y.comment("azimuth, the light rides an arm with its own azimuth and elevation (the only");
    y.comment("kinematics known).");
    y.key("", "kinematics", yaml_quoted(rig.kinematics), "how the axes move camera and light");
    y.key("", "camera_azimuth_deg", yaml_number(rig.camera_azimuth_deg),
          "world azimuth of the camera's arc (deg)");
    y.key("", "min_separation_deg", yaml_number(rig.min_separation_deg),
          "camera and light at least this far apart (deg); closer pairs are left out");
    y.key("", "settle_s", yaml_number(rig.settle_s),
          "wait after each move before the exposure (s)");
    y.key("", "exposure_s", yaml_number(rig.exposure_s), "exposure time of one capture (s)");
}

void write_rig_axis(CommentedYaml& y, Axis a, const AxisSpec& s) {
    const std::string in = "    ";
    y.key("  ", std::string(axis_name(a)), "", std::string(kAxisRoles[size_t(a)]));
    y.key(in, "min", yaml_number(s.min_deg), "lower limit (deg)");
    y.key(in, "max", yaml_number(s.max_deg), "upper limit (deg)");
    y.key(in, "max_rate_deg_per_min", yaml_number(s.max_rate_deg_per_min),
          "top speed (deg/min; GRBL $110..$115)");
    y.key(in, "accel_deg_per_s2", yaml_number(s.accel_deg_per_s2),
          "acceleration (deg/s^2; GRBL $120..$125)");
    y.key(in, "home", home_text(s),
          "where the home switch is: min, max (GRBL's way) or an angle (no soft limits)");
    y.key(in, "controller", yaml_quoted(s.controller),
          "the board it is wired to (see controllers)");
    y.key(in, "letter", std::string(1, s.letter), "its GRBL axis letter: X Y Z A B or C");
    y.key(in, "steps_per_deg", yaml_number(s.steps_per_deg),
          "motor steps per degree (GRBL $100..$105)");
}

void write_rig_controller(CommentedYaml& y, const ControllerSpec& c) {
    const std::string in = "    ";
    y.key("  ", yaml_quoted(c.name), "", "a GRBL 1.1 / grblHAL board");
    y.key(in, "address", yaml_quoted(c.address), "/dev/ttyUSB0, a pty path, or tcp:HOST:PORT");
    y.key(in, "baud", std::to_string(c.baud), "serial speed (bit/s; unused over TCP)");
    y.key(in, "trigger", std::string(trigger_kind_name(c.trigger)),
          "camera trigger: none, coolant (M8/M9, any GRBL) or aux (grblHAL M64/M65)");
    y.key(in, "trigger_pin", std::to_string(c.trigger_pin), "the aux output number (aux only)");
    y.key(in, "trigger_pulse_s", yaml_number(c.trigger_pulse_s), "trigger pulse length (s)");
    auto flag = [](bool b) { return std::string(b ? "true" : "false"); };
    y.key(in, "homing", flag(c.homing), "homing cycle enabled ($22)");
    y.key(in, "soft_limits", flag(c.soft_limits),
          "refuse targets outside the axes' ranges ($20; needs homing)");
    y.key(in, "hard_limits", flag(c.hard_limits), "limit switches stop the machine ($21)");
    y.key(in, "homing_pulloff_deg", yaml_number(c.homing_pulloff_deg),
          "distance backed off the switch after homing ($27, deg)");
    y.key(in, "homing_seek_deg_per_min", yaml_number(c.homing_seek_deg_per_min),
          "fast search for the switch ($25, deg/min)");
    y.key(in, "homing_feed_deg_per_min", yaml_number(c.homing_feed_deg_per_min),
          "slow locate on the switch ($24, deg/min)");
}

}  // namespace

std::string rig_to_commented_yaml(const RigModel& rig) {
    CommentedYaml y;
    write_rig_header(y, rig);
    y.blank();
    y.comment("Every axis: its limits, speed, acceleration, home and wiring.");
    y.key("", "axes", "", "all four, by name");
    for (Axis a : kAllAxes) write_rig_axis(y, a, rig.axis(a));
    y.blank();
    y.comment("The motion controllers the axes are wired to, and how each fires the camera.");
    y.key("", "controllers", "", "by name");
    for (const ControllerSpec& c : rig.controllers) write_rig_controller(y, c);
    return y.text();
}

}  // namespace btf
