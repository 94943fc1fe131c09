// GRBL 1.1 / grblHAL `error:N` and `ALARM:N` codes as enums whose values are the wire codes,
// with one table per kind giving each code's name and meaning; every text lookup reads it.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace btf {

/// The `error:N` codes of GRBL 1.1 (grblHAL shares 1..38), named after GRBL's STATUS_* ones.
enum class GrblError : int {
    ExpectedCommandLetter = 1,
    BadNumberFormat = 2,
    InvalidStatement = 3,
    NegativeValue = 4,
    SettingDisabled = 5,  ///< homing ($H) is not enabled
    SettingStepPulseMin = 6,
    SettingReadFail = 7,
    IdleError = 8,     ///< a '$' command needs Idle
    SystemGcLock = 9,  ///< G-code locked out in Alarm or Jog
    SoftLimitError = 10,
    Overflow = 11,
    MaxStepRateExceeded = 12,
    CheckDoor = 13,
    LineLengthExceeded = 14,
    TravelExceeded = 15,
    InvalidJogCommand = 16,
    SettingDisabledLaser = 17,
    GcodeUnsupportedCommand = 20,
    GcodeModalGroupViolation = 21,
    GcodeUndefinedFeedRate = 22,
    GcodeCommandValueNotInteger = 23,
    GcodeAxisCommandConflict = 24,
    GcodeWordRepeated = 25,
    GcodeNoAxisWords = 26,
    GcodeInvalidLineNumber = 27,
    GcodeValueWordMissing = 28,
    GcodeUnsupportedCoordSys = 29,
    GcodeG53InvalidMotionMode = 30,
    GcodeAxisWordsExist = 31,
    GcodeNoAxisWordsInPlane = 32,
    GcodeInvalidTarget = 33,
    GcodeArcRadiusError = 34,
    GcodeNoOffsetsInPlane = 35,
    GcodeUnusedWords = 36,
    GcodeG43DynamicAxisError = 37,
    GcodeMaxValueExceeded = 38,
};

/// The `ALARM:N` codes of GRBL 1.1 (grblHAL shares 1..9), named after GRBL's EXEC_ALARM_* ones.
enum class GrblAlarm : int {
    HardLimit = 1,
    SoftLimit = 2,
    AbortCycle = 3,  ///< reset while in motion
    ProbeFailInitial = 4,
    ProbeFailContact = 5,
    HomingFailReset = 6,
    HomingFailDoor = 7,
    HomingFailPulloff = 8,
    HomingFailApproach = 9,  ///< the switch was not found within the search distance
};

/// The number a code has on the wire.
constexpr int wire_code(GrblError e) {
    return static_cast<int>(e);
}
constexpr int wire_code(GrblAlarm a) {
    return static_cast<int>(a);
}

/// One table row: the code, its short title as GRBL's code tables give it, and its meaning.
template <class Code>
struct GrblCodeInfo {
    Code code;
    std::string_view title;
    std::string_view meaning;
};

/// Every GRBL 1.1 error and alarm code, in code order.
std::span<const GrblCodeInfo<GrblError>> grbl_error_table();
std::span<const GrblCodeInfo<GrblAlarm>> grbl_alarm_table();

/// The table row of a wire code; nullopt for codes GRBL 1.1 does not define.
std::optional<GrblCodeInfo<GrblError>> grbl_error_info(int code);
std::optional<GrblCodeInfo<GrblAlarm>> grbl_alarm_info(int code);

/// "Title: meaning" of an error code, e.g. "Unsupported command: unsupported or invalid
/// g-code command found in block". Codes GRBL 1.1 does not define say so.
std::string grbl_error_text(int code);
inline std::string grbl_error_text(GrblError e) {
    return grbl_error_text(wire_code(e));
}
/// Meaning of an alarm code, e.g. "Hard limit triggered: ... re-homing is highly recommended".
std::string grbl_alarm_text(int code);
inline std::string grbl_alarm_text(GrblAlarm a) {
    return grbl_alarm_text(wire_code(a));
}
/// True for alarms after which GRBL cannot vouch for the machine position (re-home); unknown
/// codes count as losing it.
bool grbl_alarm_loses_position(int code);

}  // namespace btf
