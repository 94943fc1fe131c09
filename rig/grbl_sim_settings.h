// The $ settings of a simulated GRBL 1.1h or grblHAL board: which numbers the flavour has,
// how `$$` prints each one, and the firmware's own checks when `$N=value` stores one (GRBL:
// error:3 unknown, 4 negative, 6 step pulse, 10 soft limits without homing, integers
// truncated; grblHAL: error:53 unknown, 23 not an integer, 52 out of range, ...). The values
// live for the board's lifetime, as in its EEPROM: resets and power cycles keep them.
#pragma once

#include <cstddef>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "rig/grbl_simulator.h"

namespace btf {

class SimSettings {
  public:
    /// The flavour's settings for a board of `axis_count` axes, at the firmware's defaults.
    SimSettings(GrblFlavor flavor, size_t axis_count);

    bool has(int number) const { return values_.count(number) > 0; }
    double get(int number) const { return values_.at(number); }
    /// Sets a value as the board was configured before it started, without the firmware's
    /// checks. InputError("simulator settings") for a number the flavour does not have.
    void configure(int number, double value);
    /// `$N=text` as the firmware stores it: 0 when stored, else the error:N code it answers.
    /// (Whether the board is idle enough to accept it is the caller's check.)
    int store(int number, std::string_view text);
    /// $RST=$: every setting back to the firmware's defaults.
    void restore_defaults() { *this = SimSettings(flavor_, axis_count_); }
    /// The `$$` report: one "$N=value" line per setting, formatted as the firmware does.
    std::vector<std::string> report() const;
    const std::map<int, double>& values() const { return values_; }
    /// grblHAL's homing-cycle settings $44.. (one per axis, at least three); 0 on GRBL.
    int homing_cycle_count() const { return cycles_; }

  private:
    enum class Kind { Decimal, Int8, Flag, Bool, Bits, AxisMask, Radio, Integer };
    struct Spec {
        Kind kind = Kind::Decimal;
        int decimals = 3;  ///< Decimal: digits after the point in `$$`
        int count = 0;     ///< Bits: bits that exist; Radio: choices
        double min = 0, max = 0;
        bool has_min = false, has_max = false;
    };
    void define(int number, Spec spec, double value);
    int store_grbl(int number, const Spec& spec, std::string_view text);
    int store_grblhal(int number, const Spec& spec, std::string_view text);
    int apply(int number, double value);

    GrblFlavor flavor_;
    size_t axis_count_;
    int cycles_ = 0;
    std::map<int, Spec> specs_;
    std::map<int, double> values_;
};

}  // namespace btf
