// The $ settings a rig implies for each of its GRBL/grblHAL boards (steps, rates,
// accelerations, travel, homing and limits), how a board's reported settings compare with
// them, and how an axis' rig angles map to the board's machine coordinates. Pure functions:
// the driver checks a board with them on connect, `btf rig configure` writes them, and the
// simulated board starts from them.
//
// Machine coordinates, GRBL's way: with homing enabled every axis' machine space is
// [-travel, 0] whichever way it homes. Homing toward max ($23 bit clear) finds the switch at
// machine 0 and stops at -pull-off; homing toward min ($23 bit set) finds it at -travel and
// stops at -travel + pull-off. So a rig axis [min, max] with `home: min` or `home: max` maps
// to machine = angle - max either way, and soft limits ($20) guard exactly the rig's range.
// Without homing, machine 0 is wherever the board powered up: the rig's home.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "rig/rig_model.h"

namespace btf {

/// One $ setting the rig expects. With a mask, only those bits are compared (and written).
struct ExpectedSetting {
    int number = 0;
    double value = 0;
    unsigned mask = 0;  ///< 0: compare the number; else compare (reported & mask)
    std::string what;   ///< "max rate (deg/min)", "homing direction"...
    std::string axis;   ///< the rig axis it belongs to, or "" for a board setting
    char letter = 0;    ///< its GRBL letter, or 0
};

/// Every setting the rig implies for `controller`, in $ order. InputError for an unknown one.
std::vector<ExpectedSetting> controller_settings(const RigModel& rig,
                                                 const std::string& controller);

/// A setting that disagrees with the rig file.
struct SettingMismatch {
    ExpectedSetting expected;
    std::optional<double> reported;  ///< nullopt: the controller does not report it
    std::string describe() const;
};

/// The board's reported settings ($$, number → text) against the rig's; `tolerance` relative.
/// On grblHAL (it reports $44..$49) also checks that every axis is in a homing cycle.
std::vector<SettingMismatch> compare_settings(const std::vector<ExpectedSetting>& expected,
                                              const std::map<int, std::string>& reported,
                                              double tolerance = 1e-3);

/// The "$N=value" line that makes the board's setting what the rig expects, keeping the bits
/// of a masked setting that the rig does not own.
std::string setting_line(const SettingMismatch& m);

/// How the board homes, read from its settings (the rig's expectation where it reports none).
struct HomingSetup {
    bool enabled = false;           ///< $22 bit 0
    unsigned toward_min_mask = 0;   ///< $23: axes (bit per GRBL letter index) homing toward min
    bool origin_at_switch = false;  ///< grblHAL $22 bit 3: machine 0 is set where homing ends
    double pulloff_deg = 0;         ///< $27
    std::optional<unsigned> cycles_mask;  ///< grblHAL: union of $44..$49; nullopt on GRBL
};
HomingSetup homing_setup(const std::map<int, std::string>& reported,
                         const std::vector<ExpectedSetting>& expected);

/// Setting `n` of a `$$` report as a number, if reported and numeric.
std::optional<double> reported_number(const std::map<int, std::string>& reported, int n);

/// GRBL's index of an axis letter: X 0, Y 1, Z 2, A 3, B 4, C 5 (or -1).
int grbl_axis_index(char letter);

/// Rig angle ↔ machine coordinate of one axis: machine = angle - zero_deg.
struct MachineMapping {
    double zero_deg = 0;                      ///< the rig angle at machine 0
    double machine_min = 0, machine_max = 0;  ///< the rig's range in machine coordinates
    double to_machine(double deg) const { return deg - zero_deg; }
    double to_rig(double machine) const { return machine + zero_deg; }
};
MachineMapping machine_mapping(const AxisSpec& axis, const HomingSetup& homing);

}  // namespace btf
