// The G-code subset a simulated GRBL controller understands (G0/G1, G4, G53, G90/G91, M7-M9,
// grblHAL's M62-M65 aux outputs, F, P, N and axis words), parsed from one received line into
// its words, or into the error:N GRBL would answer.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "rig/grbl_codes.h"

namespace btf {

/// One parsed block. Fields not in the line keep their "absent" value.
struct SimGcodeBlock {
    std::optional<GrblError> error;
    int motion = -1;  ///< 0 or 1 when given
    bool g53 = false, g4 = false;
    int distance = -1;  ///< 90 or 91
    int coolant = -1;   ///< 7, 8 or 9
    int aux = -1;       ///< 62..65
    std::optional<double> f, p;
    std::map<size_t, double> axes;  ///< board axis index → value
};

/// The line as GRBL sees it: upper case, without spaces, (comments) or a ;comment.
std::string normalize_gcode_line(const std::string& raw);

/// Parses a normalised line for a board with axis `letters` (GRBL order, e.g. "XYZA").
SimGcodeBlock parse_sim_gcode(const std::string& line, std::string_view letters);

}  // namespace btf
