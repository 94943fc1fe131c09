// `btf rig console`: an interactive line console to one GRBL/grblHAL controller, headless, in
// the manner of UGS's or cncjs's console. Lines go to the controller and their replies come
// back with every error and alarm in words; `?` `!` `~` and `^X` are the real-time commands
// (status, feed hold, cycle start, soft reset); `$H` homes under the homing timeout; what the
// controller says by itself is shown as it arrives. `history` lists the session's lines.
#pragma once

#include <cstdio>
#include <string>

#include "rig/grbl_controller.h"

namespace btf {

struct ConsoleOptions {
    /// Lines are appended here as they are sent (e.g. ~/.btf_rig_history); "" keeps none.
    std::string history_file;
    bool prompt = false;  ///< print "> " before each line (on a terminal)
};

/// What a controller line means, in words: "error:9 (G-code locked out during alarm or jog
/// state)", "ALARM:2 (Soft limit: ...)", anything else as it is.
std::string explain_controller_line(const std::string& line);

/// Runs the console on a connected controller until end of input on `in_fd` or `exit`;
/// returns the number of lines and commands sent.
int run_console(GrblController& controller, int in_fd, std::FILE* out,
                const ConsoleOptions& options = {});

}  // namespace btf
