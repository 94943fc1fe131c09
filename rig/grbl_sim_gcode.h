// The G-code subset a simulated GRBL controller understands (G0/G1, G4, G17, G20/G21, G53,
// G54, G90/G91, G94, M3-M5 with S, M7-M9, grblHAL's M62-M65 aux outputs, F, P, S, N and axis
// words), and `$J=` jog lines, parsed from one received line into their words, or into the
// error:N the flavour's firmware would answer.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "rig/grbl_codes.h"
#include "rig/grbl_simulator.h"

namespace btf {

/// One parsed block. Fields not in the line keep their "absent" value.
struct SimGcodeBlock {
    std::optional<GrblError> error;
    int motion = -1;  ///< 0 or 1 when given
    bool g53 = false, g4 = false;
    int distance = -1;  ///< 90 or 91
    int units = -1;     ///< 20 (inches) or 21 (mm)
    int coolant = -1;   ///< 7, 8 or 9
    int spindle = -1;   ///< 3, 4 or 5
    int aux = -1;       ///< 62..65
    std::optional<double> f, p, s;
    std::map<size_t, double> axes;  ///< board axis index → value
};

/// The line as GRBL sees it: upper case, without spaces, (comments) or a ;comment.
std::string normalize_gcode_line(const std::string& raw);

/// Parses a normalised G-code line for a board with axis `letters` (GRBL order, e.g.
/// "XYZA"). M7 and M62-M65 are grblHAL's: GRBL 1.1h (default build) answers error:20.
SimGcodeBlock parse_sim_gcode(const std::string& line, std::string_view letters, GrblFlavor flavor);

/// Parses the words of a `$J=` line (what follows the '='), with the checks GRBL's parser
/// makes of a jog: F is required (error:22), only G20/G21, G90/G91 and G53 may appear with the
/// axis words (others error:16), no S or P (error:36).
SimGcodeBlock parse_sim_jog(const std::string& words, std::string_view letters, GrblFlavor flavor);

}  // namespace btf
