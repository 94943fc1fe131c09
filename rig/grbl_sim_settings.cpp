#include "rig/grbl_sim_settings.h"

#include <fmt/format.h>

#include <cctype>
#include <cmath>

#include "core/error.h"
#include "rig/grbl_codes.h"

namespace btf {

namespace {

/// A number at the start of `text` the way the firmware's read_float() takes one: a sign,
/// digits and at most one point, no exponent. False when no digit was read.
bool read_number(std::string_view text, double& value, size_t& used) {
    size_t i = 0;
    bool negative = false;
    if (i < text.size() && (text[i] == '-' || text[i] == '+')) negative = text[i++] == '-';
    double v = 0, scale = 1;
    bool digits = false, point = false;
    for (; i < text.size(); ++i) {
        char c = text[i];
        if (std::isdigit(static_cast<unsigned char>(c))) {
            digits = true;
            if (point) {
                scale /= 10;
                v += (c - '0') * scale;
            } else {
                v = v * 10 + (c - '0');
            }
        } else if (c == '.' && !point) {
            point = true;
        } else {
            break;
        }
    }
    value = negative ? -v : v;
    used = i;
    return digits;
}

constexpr int code(GrblError e) {
    return wire_code(e);
}

// grblHAL's status codes beyond GRBL's table (errors.h of grblHAL/core).
constexpr int kHalValueOutOfRange = 52;  // Status_SettingValueOutOfRange
constexpr int kHalSettingDisabled = 53;  // Status_SettingDisabled: no such setting

}  // namespace

void SimSettings::define(int number, Spec spec, double value) {
    specs_[number] = spec;
    values_[number] = value;
}

SimSettings::SimSettings(GrblFlavor flavor, size_t axis_count)
    : flavor_(flavor), axis_count_(axis_count) {
    auto dec = [](int decimals = 3) { return Spec{Kind::Decimal, decimals}; };
    if (flavor == GrblFlavor::Grbl11) {
        // settings.c / report.c of GRBL 1.1h: flags and masks are uint8, the rest floats.
        Spec int8{Kind::Int8}, flag{Kind::Flag};
        for (int n : {0, 1, 2, 3, 10, 23, 26}) define(n, int8, 0);
        for (int n : {4, 5, 6, 13, 20, 21, 22, 32}) define(n, flag, 0);
        for (int n : {11, 12, 24, 25, 27}) define(n, dec(), 0);
        for (int n : {30, 31}) define(n, dec(0), 0);  // spindle rpm: whole numbers
        values_[0] = 10;
        values_[1] = 25;
        values_[10] = 1;
        values_[26] = 250;
    } else {
        // grblHAL/core settings.c: each setting has a format, checked on store.
        auto bits = [](int count) { return Spec{Kind::Bits, 0, count}; };
        Spec mask{Kind::AxisMask}, boolean{Kind::Bool};
        Spec pulse = dec(1);
        pulse.min = 2.0;
        pulse.has_min = true;
        define(0, pulse, 5.0);
        Spec idle{Kind::Integer};
        idle.max = 65535;
        idle.has_max = true;
        define(1, idle, 25);
        for (int n : {2, 3, 4, 5, 23}) define(n, mask, 0);
        define(6, bits(1), 0);
        define(10, bits(14), 511);  // MPos, Bf, Ln, FS, Pn, WCO, Ov, PRB, WCO sync
        define(13, boolean, 0);
        define(20, boolean, 0);
        define(21, bits(3), 0);
        define(22, bits(11), 0);
        define(26, Spec{Kind::Integer}, 250);
        define(32, Spec{Kind::Radio, 0, 3}, 0);
        define(40, boolean, 0);
        Spec passes{Kind::Int8};
        passes.min = 1;
        passes.max = 128;
        passes.has_min = passes.has_max = true;
        define(43, passes, 1);
        for (int n : {11, 12, 27, 30, 31}) define(n, dec(), 0);
        define(24, dec(1), 25);
        define(25, dec(1), 500);
        // The rest of grblHAL's $$ (its defaults as the simulator build reports them): the
        // board has them, the rig does not care.
        define(4, mask, 15);
        define(9, bits(4), 1);
        for (int n : {14, 17}) define(n, bits(4), 0);
        define(15, bits(2), 0);
        define(18, mask, 0);
        define(19, bits(1), 0);
        define(28, dec(), 0.1);
        define(29, dec(1), 0);
        define(33, dec(1), 5000);
        for (int n : {34, 35}) define(n, dec(1), 0);
        define(36, dec(1), 100);
        define(37, mask, 0);
        define(39, boolean, 1);
        define(41, bits(3), 0);
        define(42, Spec{Kind::Radio, 0, 3}, 2);
        define(56, dec(1), 5);
        define(57, dec(1), 100);
        Spec target = dec(1);
        target.min = -100000;
        target.has_min = true;
        define(58, target, -5);
        define(59, dec(1), 500);
        for (int n : {60, 62, 64}) define(n, boolean, 0);
        for (int n : {61, 65}) define(n, bits(2), 0);
        define(63, bits(3), 3);
        // $44..$46 always, one more per axis beyond three (N_AXIS > 3: $47, ...).
        cycles_ = static_cast<int>(std::max<size_t>(3, axis_count));
        for (int c = 0; c < cycles_; ++c) define(44 + c, mask, c == 0 ? 4 : c == 1 ? 3 : 0);
    }
    values_[11] = 0.010;
    values_[12] = 0.002;
    values_[24] = 25;
    values_[25] = 500;
    values_[27] = 1;
    values_[30] = 1000;
    for (size_t i = 0; i < axis_count; ++i) {
        int k = static_cast<int>(i);
        define(100 + k, dec(flavor == GrblFlavor::Grbl11 ? 3 : 5), 250);  // grblHAL: 250.00000
        define(110 + k, dec(), 500);
        define(120 + k, dec(), 10);
        define(130 + k, dec(), 200);
    }
}

void SimSettings::configure(int number, double value) {
    if (!has(number))
        throw InputError("simulator settings",
                         fmt::format("${} is not a setting of a {} board with {} axes", number,
                                     grbl_flavor_name(flavor_), axis_count_));
    values_[number] = value;
}

std::vector<std::string> SimSettings::report() const {
    std::vector<std::string> lines;
    for (auto [n, v] : values_) {
        const Spec& s = specs_.at(n);
        lines.push_back(s.kind == Kind::Decimal ? fmt::format("${}={:.{}f}", n, v, s.decimals)
                                                : fmt::format("${}={}", n, std::lround(v)));
    }
    return lines;
}

int SimSettings::store(int number, std::string_view text) {
    auto it = specs_.find(number);
    if (it == specs_.end())
        return flavor_ == GrblFlavor::Grbl11 ? code(GrblError::InvalidStatement)
                                             : kHalSettingDisabled;
    return flavor_ == GrblFlavor::Grbl11 ? store_grbl(number, it->second, text)
                                         : store_grblhal(number, it->second, text);
}

// GRBL 1.1h (system.c, settings.c): a float, nothing after it, not negative; flags and
// masks keep trunc(value) as a byte.
int SimSettings::store_grbl(int number, const Spec& spec, std::string_view text) {
    double v = 0;
    size_t used = 0;
    if (!read_number(text, v, used)) return code(GrblError::BadNumberFormat);
    if (used != text.size()) return code(GrblError::InvalidStatement);
    if (v < 0) return code(GrblError::NegativeValue);
    double whole = std::trunc(v);
    if (number == 0 && whole < 3) return code(GrblError::SettingStepPulseMin);
    if (spec.kind == Kind::Int8) v = std::fmod(whole, 256.0);
    if (spec.kind == Kind::Flag) v = whole != 0 ? 1 : 0;
    return apply(number, v);
}

// grblHAL (settings.c settings_store_setting, setting_validate_me): integers are read as
// unsigned integers ("1.0" is fine, "1.5" is not), then checked against the setting's format.
int SimSettings::store_grblhal(int number, const Spec& spec, std::string_view text) {
    double v = 0;
    size_t used = 0;
    if (spec.kind == Kind::Decimal) {
        if (!read_number(text, v, used)) return code(GrblError::BadNumberFormat);
        if (spec.has_min && v < spec.min)
            return number == 0 ? code(GrblError::SettingStepPulseMin) : kHalValueOutOfRange;
        if (!spec.has_min && v < 0) return code(GrblError::NegativeValue);
        if (spec.has_max && v > spec.max) return kHalValueOutOfRange;
        return apply(number, v);
    }
    if (!text.empty() && text[0] == '-') return code(GrblError::NegativeValue);
    if (!read_number(text, v, used)) return code(GrblError::BadNumberFormat);
    if (v != std::trunc(v)) return code(GrblError::GcodeCommandValueNotInteger);
    bool in_range = true;
    switch (spec.kind) {
        case Kind::Bool:
            in_range = v == 0 || v == 1;
            break;
        case Kind::Bits:
            in_range = v < std::ldexp(1.0, spec.count);
            break;
        case Kind::AxisMask:
            in_range = v < std::ldexp(1.0, static_cast<int>(axis_count_));
            break;
        case Kind::Radio:
            in_range = v < spec.count;
            break;
        default:
            in_range = (!spec.has_min || v >= spec.min) && (!spec.has_max || v <= spec.max);
            break;
    }
    if (!in_range) return kHalValueOutOfRange;
    return apply(number, v);
}

// What storing a value does beyond keeping it: soft limits need homing, and turning homing
// off turns them off (grblHAL clears every homing flag with it).
int SimSettings::apply(int number, double value) {
    if (number == 20 && value != 0 && (std::lround(get(22)) & 1) == 0)
        return code(GrblError::SoftLimitError);
    if (number == 22 && (std::lround(value) & 1) == 0) {
        values_[20] = 0;
        if (flavor_ == GrblFlavor::GrblHal) {
            value = 0;
            values_[40] = 0;
        }
    }
    values_[number] = value;
    return 0;
}

}  // namespace btf
