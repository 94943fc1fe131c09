#include "rig/controller_settings.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"
#include "rig/grbl_protocol.h"

namespace btf {

namespace {

constexpr std::string_view kLetters = "XYZABC";

unsigned bits(double v) {
    return v >= 0 && v < 65536 ? static_cast<unsigned>(std::lround(v)) : 0u;
}

}  // namespace

std::optional<double> reported_number(const std::map<int, std::string>& reported, int n) {
    auto it = reported.find(n);
    if (it == reported.end()) return std::nullopt;
    return GrblSetting{n, it->second}.number_value();
}

int grbl_axis_index(char letter) {
    auto i = kLetters.find(letter);
    return i == std::string_view::npos ? -1 : static_cast<int>(i);
}

std::vector<ExpectedSetting> controller_settings(const RigModel& rig,
                                                 const std::string& controller) {
    const ControllerSpec& c = rig.require_controller(controller);
    std::vector<ExpectedSetting> out;
    unsigned used = 0, toward_min = 0;
    std::vector<std::pair<Axis, int>> axes;  // rig axis, GRBL index
    for (Axis a : kAllAxes) {
        const AxisSpec& s = rig.axis(a);
        if (s.controller != controller) continue;
        int i = grbl_axis_index(s.letter);
        axes.push_back({a, i});
        used |= 1u << i;
        if (s.homes_to_min()) toward_min |= 1u << i;
    }
    auto board = [&](int n, double v, unsigned mask, const char* what) {
        out.push_back({n, v, mask, what, "", 0});
    };
    board(20, c.soft_limits, 0, "soft limits");
    board(21, c.hard_limits, 0, "hard limits");
    board(22, c.homing, 1, "homing enabled");
    if (c.homing) {
        // Only the bits of axes whose switch is at an end are the rig's to say.
        unsigned owned = 0;
        for (auto [a, i] : axes)
            if (rig.axis(a).homes_to_min() || rig.axis(a).homes_to_max()) owned |= 1u << i;
        if (owned) board(23, toward_min & owned, owned, "homing direction (bit set: toward min)");
        board(24, c.homing_feed_deg_per_min, 0, "homing feed (deg/min)");
        board(25, c.homing_seek_deg_per_min, 0, "homing seek (deg/min)");
        board(27, c.homing_pulloff_deg, 0, "homing pull-off (deg)");
    }
    struct PerAxis {
        int base;
        const char* what;
        double AxisSpec::*field;
    };
    for (PerAxis p : {PerAxis{100, "steps per degree", &AxisSpec::steps_per_deg},
                      PerAxis{110, "max rate (deg/min)", &AxisSpec::max_rate_deg_per_min},
                      PerAxis{120, "acceleration (deg/s^2)", &AxisSpec::accel_deg_per_s2},
                      PerAxis{130, "max travel (deg)", nullptr}})
        for (auto [a, i] : axes) {
            const AxisSpec& s = rig.axis(a);
            double v = p.field ? s.*(p.field) : s.max_deg - s.min_deg;
            out.push_back({p.base + i, v, 0, p.what, std::string(axis_name(a)), s.letter});
        }
    return out;
}

std::string SettingMismatch::describe() const {
    const ExpectedSetting& e = expected;
    std::string whose =
        e.axis.empty() ? std::string() : fmt::format(" for axis '{}' ({})", e.axis, e.letter);
    if (e.number >= 44 && e.number <= 49)
        return fmt::format("axis '{}' ({}) is in no homing cycle ($44..$49): $H would not home it",
                           e.axis, e.letter);
    if (!reported)
        return fmt::format("${} ({}{}) not reported by the controller", e.number, e.what, whose);
    if (e.mask)
        return fmt::format("${}={:g} but the rig has {} {} (compared in the bit mask {}){}",
                           e.number, *reported, e.what, bits(e.value), e.mask, whose);
    return fmt::format("${}={:g} but the rig has {} {:g}{}", e.number, *reported, e.what, e.value,
                       whose);
}

std::string setting_line(const SettingMismatch& m) {
    const ExpectedSetting& e = m.expected;
    double v = e.value;
    if (e.mask) {
        unsigned keep = m.reported ? bits(*m.reported) & ~e.mask : 0u;
        v = keep | (bits(e.value) & e.mask);
    }
    return fmt::format("${}={}", e.number, v);
}

std::vector<SettingMismatch> compare_settings(const std::vector<ExpectedSetting>& expected,
                                              const std::map<int, std::string>& reported,
                                              double tolerance) {
    std::vector<SettingMismatch> out;
    for (const ExpectedSetting& e : expected) {
        std::optional<double> v = reported_number(reported, e.number);
        if (!reported.count(e.number)) {
            out.push_back({e, std::nullopt});
            continue;
        }
        bool same = v && (e.mask ? (bits(*v) & e.mask) == (bits(e.value) & e.mask)
                                 : std::abs(*v - e.value) <= tolerance * std::abs(e.value) ||
                                       *v == e.value);
        if (!same) out.push_back({e, v ? *v : std::nan("")});
    }
    // grblHAL homes the axes of the cycles $44..$49, in that order; an axis in none of them
    // is never homed. GRBL 1.1 (no $44) homes all of its axes.
    // Checked when the rig wants homing, whatever the board has now: configure enables
    // homing and puts the axes in cycles in one go.
    HomingSetup h = homing_setup(reported, expected);
    bool rig_homes = false;
    for (const ExpectedSetting& e : expected) rig_homes |= e.number == 22 && e.value != 0;
    if (rig_homes && h.cycles_mask)
        for (const ExpectedSetting& e : expected)
            if (e.number >= 100 && e.number < 106) {
                int i = e.number - 100;
                if (!(*h.cycles_mask & (1u << i))) {
                    // Propose adding it to cycle $46 (grblHAL's default leaves it empty).
                    unsigned cycle = bits(reported_number(reported, 46).value_or(0));
                    out.push_back(
                        {{46, double(cycle | (1u << i)), 0, "homing cycle", e.axis, e.letter},
                         double(cycle)});
                }
            }
    return out;
}

HomingSetup homing_setup(const std::map<int, std::string>& reported,
                         const std::vector<ExpectedSetting>& expected) {
    auto value = [&](int n) -> std::optional<double> {
        if (auto v = reported_number(reported, n)) return v;
        for (const ExpectedSetting& e : expected)
            if (e.number == n) return e.value;
        return std::nullopt;
    };
    HomingSetup h;
    unsigned homing = bits(value(22).value_or(0));
    h.enabled = homing & 1u;
    // grblHAL's $22 is a mask (bit 3: set the machine origin where homing ends); GRBL's is 0/1.
    bool grblhal = reported.count(44) > 0;
    h.origin_at_switch = grblhal && (homing & 8u);
    h.toward_min_mask = bits(value(23).value_or(0));
    h.pulloff_deg = value(27).value_or(0);
    if (grblhal) {
        unsigned cycles = 0;
        for (int n = 44; n <= 49; ++n) cycles |= bits(reported_number(reported, n).value_or(0));
        h.cycles_mask = cycles;
    }
    return h;
}

MachineMapping machine_mapping(const AxisSpec& axis, const HomingSetup& homing) {
    int i = grbl_axis_index(axis.letter);
    bool toward_min = i >= 0 && (homing.toward_min_mask & (1u << i));
    double travel = axis.max_deg - axis.min_deg;
    MachineMapping m;
    if (!homing.enabled) {
        m.zero_deg = axis.home_deg;  // machine 0 is where the board powered up: home
    } else if (homing.origin_at_switch) {
        // grblHAL "set machine origin to 0": 0 is where the pull-off ends.
        m.zero_deg = axis.home_deg + (toward_min ? homing.pulloff_deg : -homing.pulloff_deg);
    } else {
        // The switch is at machine 0 (toward max) or at -travel (toward min).
        m.zero_deg = axis.home_deg + (toward_min ? travel : 0.0);
    }
    m.machine_min = m.to_machine(axis.min_deg);
    m.machine_max = m.to_machine(axis.max_deg);
    return m;
}

}  // namespace btf
