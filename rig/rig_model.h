// The rig model: axes with limits, rates, accelerations and home, the controller each axis
// is wired to, and the timing constants of a capture. Loaded from strict YAML or built in.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "rig/motion.h"

namespace btf {

/// The four axes of an arm4 rig, in the order of every per-axis array.
enum class Axis { Turntable = 0, CameraTilt = 1, LightAzimuth = 2, LightTilt = 3 };
constexpr int kAxisCount = 4;
constexpr std::array<Axis, kAxisCount> kAllAxes = {Axis::Turntable, Axis::CameraTilt,
                                                   Axis::LightAzimuth, Axis::LightTilt};

/// "turntable", "camera_tilt", "light_azimuth", "light_tilt".
std::string_view axis_name(Axis);
/// The axis with that name, if any.
std::optional<Axis> axis_from_name(std::string_view name);

/// Limits, dynamics, home and wiring of one axis (degrees).
struct AxisSpec {
    double min_deg = 0, max_deg = 0, max_rate_deg_per_min = 0, accel_deg_per_s2 = 0, home_deg = 0;
    std::string controller;    ///< name of a ControllerSpec
    char letter = 'X';         ///< GRBL axis letter: X Y Z A B C
    double steps_per_deg = 0;  ///< compared with the controller's $100.. settings
    /// deg/s and deg/s² for rig/motion.h.
    AxisDynamics dynamics() const { return {max_rate_deg_per_min / 60.0, accel_deg_per_s2}; }
    /// The home switch sits at an end of the range: homing runs toward min or toward max.
    bool homes_to_min() const { return home_deg == min_deg; }
    bool homes_to_max() const { return home_deg == max_deg; }
    bool contains(double deg, double tolerance = 1e-9) const {
        return deg >= min_deg - tolerance && deg <= max_deg + tolerance;
    }
    friend bool operator==(const AxisSpec&, const AxisSpec&) = default;
};

/// How a controller fires the camera: not at all, flood coolant (M8/M9, any GRBL), or a
/// grblHAL auxiliary output (M64/M65 P<pin>).
enum class TriggerKind { None, Coolant, Aux };
/// "none", "coolant", "aux": the rig file's spelling.
std::string_view trigger_kind_name(TriggerKind);
/// The kind with that name, if any.
std::optional<TriggerKind> trigger_kind_from_name(std::string_view name);

/// One motion controller (a GRBL board), how it homes and limits its axes, and how it fires
/// the camera trigger. The homing and limit fields are the board's $20-$27 settings, checked
/// on connect and written by `btf rig configure`.
struct ControllerSpec {
    std::string name;
    std::string address;  ///< "/dev/ttyUSB0", a pty path, or "tcp:HOST:PORT"
    int baud = 115200;
    TriggerKind trigger = TriggerKind::None;
    int trigger_pin = 0;
    double trigger_pulse_s = 0.05;
    bool homing = true;                    ///< $22: homing cycle enabled
    bool soft_limits = true;               ///< $20: refuse targets outside [-travel, 0]
    bool hard_limits = false;              ///< $21: limit switches stop the machine
    double homing_pulloff_deg = 1;         ///< $27
    double homing_seek_deg_per_min = 600;  ///< $25
    double homing_feed_deg_per_min = 60;   ///< $24
    friend bool operator==(const ControllerSpec&, const ControllerSpec&) = default;
};

/// A complete rig: kinematics, axes, controllers and per-capture timing.
struct RigModel {
    std::string name, kinematics;  ///< kinematics: "arm4"
    double camera_azimuth_deg = 0, min_separation_deg = 6, settle_s = 0.25, exposure_s = 0.1;
    std::array<AxisSpec, kAxisCount> axes;  ///< indexed by Axis
    std::vector<ControllerSpec> controllers;

    const AxisSpec& axis(Axis a) const { return axes[size_t(a)]; }
    AxisSpec& axis(Axis a) { return axes[size_t(a)]; }
    /// The controller with that name, or nullptr.
    const ControllerSpec* controller(std::string_view name) const;
    /// The controller with that name; InputError("controller", ... known: ...) if none.
    const ControllerSpec& require_controller(std::string_view name) const;
    /// Per-axis dynamics in Axis order, for coordinated_move_time.
    std::array<AxisDynamics, kAxisCount> dynamics() const;
    /// Time spent per capture once the axes have arrived.
    double capture_s() const { return settle_s + exposure_s; }
    friend bool operator==(const RigModel&, const RigModel&) = default;
};

/// Names of the built-in rigs: "arm4".
std::vector<std::string> rig_preset_names();

/// The YAML text of a built-in rig (see rig_preset_names()); throws InputError otherwise.
std::string_view builtin_rig_yaml(const std::string& name);

/// A built-in rig name, or a YAML rig file. Throws InputError "file:line: key 'a.b': ...".
RigModel load_rig(const std::string& name_or_file);

/// Parses a rig mapping strictly; `source` is the file, `path` the key prefix ("" or "rig").
RigModel rig_from_yaml(const YAML::Node& node, const std::string& source, const std::string& path);

/// The rig as YAML text in the rig-file schema, each line prefixed by `indent`.
std::string rig_to_yaml(const RigModel& rig, const std::string& indent = "");

/// The rig as a commented rig file (`btf rig show`): one key per line, each explained with
/// its unit, for a person to start their own from. Reads back to the same rig.
std::string rig_to_commented_yaml(const RigModel& rig);

}  // namespace btf
