#include "rig/grbl_codes.h"

#include <fmt/format.h>

#include <algorithm>

namespace btf {

namespace {

// The GRBL 1.1 code tables (doc/csv/error_codes_en_US.csv and alarm_codes_en_US.csv of the
// GRBL 1.1 distribution): the title and the description of each code.
constexpr GrblCodeInfo<GrblError> kErrors[] = {
    {GrblError::ExpectedCommandLetter, "Expected command letter",
     "G-code words consist of a letter and a value; the letter was not found"},
    {GrblError::BadNumberFormat, "Bad number format",
     "missing the expected G-code word value or the number format is not valid"},
    {GrblError::InvalidStatement, "Invalid statement",
     "'$' system command not recognized or supported"},
    {GrblError::NegativeValue, "Value < 0",
     "negative value received for an expected positive value"},
    {GrblError::SettingDisabled, "Setting disabled",
     "homing cycle failure, homing is not enabled via settings"},
    {GrblError::SettingStepPulseMin, "Value < 3 usec",
     "minimum step pulse time must be greater than 3 usec"},
    {GrblError::SettingReadFail, "EEPROM read fail, using defaults",
     "an EEPROM read failed, affected values restored to defaults"},
    {GrblError::IdleError, "Not idle", "'$' command cannot be used unless the controller is IDLE"},
    {GrblError::SystemGcLock, "G-code lock",
     "G-code commands are locked out during alarm or jog state"},
    {GrblError::SoftLimitError, "Homing not enabled",
     "soft limits cannot be enabled without homing also enabled"},
    {GrblError::Overflow, "Line overflow",
     "max characters per line exceeded, the line was not executed"},
    {GrblError::MaxStepRateExceeded, "Step rate > 30kHz",
     "the '$' setting value makes the step rate exceed the maximum supported"},
    {GrblError::CheckDoor, "Check Door", "safety door detected as opened and door state initiated"},
    {GrblError::LineLengthExceeded, "Line length exceeded",
     "build info or startup line exceeds the EEPROM line length limit, not stored"},
    {GrblError::TravelExceeded, "Travel exceeded",
     "jog target exceeds machine travel, jog command ignored"},
    {GrblError::InvalidJogCommand, "Invalid jog command",
     "jog command has no '=' or contains prohibited g-code"},
    {GrblError::SettingDisabledLaser, "Setting disabled", "laser mode requires PWM output"},
    {GrblError::GcodeUnsupportedCommand, "Unsupported command",
     "unsupported or invalid g-code command found in block"},
    {GrblError::GcodeModalGroupViolation, "Modal group violation",
     "more than one g-code command from the same modal group found in block"},
    {GrblError::GcodeUndefinedFeedRate, "Undefined feed rate",
     "feed rate has not yet been set or is undefined"},
    {GrblError::GcodeCommandValueNotInteger, "Invalid gcode ID:23",
     "g-code command in block requires an integer value"},
    {GrblError::GcodeAxisCommandConflict, "Invalid gcode ID:24",
     "more than one g-code command that requires axis words found in block"},
    {GrblError::GcodeWordRepeated, "Invalid gcode ID:25", "repeated g-code word found in block"},
    {GrblError::GcodeNoAxisWords, "Invalid gcode ID:26",
     "no axis words found in block for a g-code command or modal state that requires them"},
    {GrblError::GcodeInvalidLineNumber, "Invalid gcode ID:27", "line number value is invalid"},
    {GrblError::GcodeValueWordMissing, "Invalid gcode ID:28",
     "g-code command is missing a required value word"},
    {GrblError::GcodeUnsupportedCoordSys, "Invalid gcode ID:29",
     "G59.x work coordinate systems are not supported"},
    {GrblError::GcodeG53InvalidMotionMode, "Invalid gcode ID:30",
     "G53 only allowed with G0 and G1 motion modes"},
    {GrblError::GcodeAxisWordsExist, "Invalid gcode ID:31",
     "axis words found in block when no command or modal state uses them"},
    {GrblError::GcodeNoAxisWordsInPlane, "Invalid gcode ID:32",
     "G2 and G3 arcs require at least one in-plane axis word"},
    {GrblError::GcodeInvalidTarget, "Invalid gcode ID:33", "motion command target is invalid"},
    {GrblError::GcodeArcRadiusError, "Invalid gcode ID:34", "arc radius value is invalid"},
    {GrblError::GcodeNoOffsetsInPlane, "Invalid gcode ID:35",
     "G2 and G3 arcs require at least one in-plane offset word"},
    {GrblError::GcodeUnusedWords, "Invalid gcode ID:36", "unused value words found in block"},
    {GrblError::GcodeG43DynamicAxisError, "Invalid gcode ID:37",
     "G43.1 dynamic tool length offset is not assigned to the configured tool length axis"},
    {GrblError::GcodeMaxValueExceeded, "Invalid gcode ID:38",
     "tool number greater than max supported value"},
};

constexpr GrblCodeInfo<GrblAlarm> kAlarms[] = {
    {GrblAlarm::HardLimit, "Hard limit triggered",
     "machine position is likely lost due to the sudden halt; re-homing is highly recommended"},
    {GrblAlarm::SoftLimit, "Soft limit",
     "G-code motion target exceeds machine travel; machine position safely retained, alarm may be "
     "unlocked"},
    {GrblAlarm::AbortCycle, "Reset while in motion",
     "position cannot be guaranteed, lost steps are likely; re-homing is highly recommended"},
    {GrblAlarm::ProbeFailInitial, "Probe fail",
     "the probe is not in the expected initial state before starting the probe cycle"},
    {GrblAlarm::ProbeFailContact, "Probe fail",
     "the probe did not contact the workpiece within the programmed travel"},
    {GrblAlarm::HomingFailReset, "Homing fail", "reset during active homing cycle"},
    {GrblAlarm::HomingFailDoor, "Homing fail", "safety door was opened during active homing cycle"},
    {GrblAlarm::HomingFailPulloff, "Homing fail",
     "cycle failed to clear the limit switch when pulling off; try increasing pull-off or check "
     "wiring"},
    {GrblAlarm::HomingFailApproach, "Homing fail",
     "could not find the limit switch within search distance; check wiring and max travel"},
};

template <class Code, size_t N>
std::optional<GrblCodeInfo<Code>> find_code(const GrblCodeInfo<Code> (&table)[N], int code) {
    auto it = std::find_if(std::begin(table), std::end(table),
                           [code](const auto& row) { return wire_code(row.code) == code; });
    if (it == std::end(table)) return std::nullopt;
    return *it;
}

template <class Code>
std::string code_text(const std::optional<GrblCodeInfo<Code>>& info, std::string_view kind,
                      int code) {
    if (info) return fmt::format("{}: {}", info->title, info->meaning);
    return fmt::format(
        "{} {} is not a GRBL 1.1 code (a grblHAL/FluidNC extension; see its "
        "documentation)",
        kind, code);
}

}  // namespace

std::span<const GrblCodeInfo<GrblError>> grbl_error_table() {
    return kErrors;
}

std::span<const GrblCodeInfo<GrblAlarm>> grbl_alarm_table() {
    return kAlarms;
}

std::optional<GrblCodeInfo<GrblError>> grbl_error_info(int code) {
    return find_code(kErrors, code);
}

std::optional<GrblCodeInfo<GrblAlarm>> grbl_alarm_info(int code) {
    return find_code(kAlarms, code);
}

std::string grbl_error_text(int code) {
    return code_text(grbl_error_info(code), "error", code);
}

std::string grbl_alarm_text(int code) {
    return code_text(grbl_alarm_info(code), "alarm", code);
}

bool grbl_alarm_loses_position(int code) {
    // A soft limit stops before the move; a probe failure stops under control.
    return code != wire_code(GrblAlarm::SoftLimit) &&
           code != wire_code(GrblAlarm::ProbeFailInitial) &&
           code != wire_code(GrblAlarm::ProbeFailContact);
}

}  // namespace btf
