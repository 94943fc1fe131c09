// Faults a simulated GRBL controller can be told to inject (`--fault "alarm:match=G53,code=1;
// stall:line=7,seconds=30"`): their specification, its parser, and the schedule that decides
// which faults a received line triggers.
#pragma once

#include <string>
#include <vector>

#include "rig/grbl_codes.h"

namespace btf {

/// An injected fault, triggered by the `line`-th non-empty line received (1-based) or by the
/// `nth` line containing `match`.
struct GrblFault {
    enum class Kind {
        Drop,       ///< close the connection instead of answering
        Error,      ///< answer error:code
        Alarm,      ///< raise ALARM:code halfway through the line's motion
        Garbage,    ///< send a line of garbage bytes before the reply
        Stall,      ///< answer only after `seconds` (status reports stall too)
        LoseSteps,  ///< the line's move ends `deg` off on `axis` (reported, as by an encoder)
    };
    Kind kind = Kind::Error;
    int line = 0;
    std::string match;
    int nth = 1;
    int code = 0;  ///< a wire code; any number, so that firmware extensions can be tried
    double seconds = 0;
    char axis = 'X';
    double deg = 0;
};

/// Parses "KIND[:key=value,...][; ...]" with KIND one of drop, error, alarm, garbage, stall,
/// lose-steps and keys line, match, nth, code, seconds, axis, deg; e.g.
/// "error:match=G53,nth=2,code=20; stall:line=4,seconds=30". An error defaults to
/// GrblError::GcodeUnsupportedCommand, an alarm to GrblAlarm::HardLimit. Throws
/// InputError("--fault").
std::vector<GrblFault> parse_fault_spec(const std::string& spec);

/// Which faults fire for which received line, counting matches as lines arrive.
class FaultSchedule {
  public:
    explicit FaultSchedule(std::vector<GrblFault> faults = {});
    /// The faults triggered by the `line_number`-th non-empty line, `text` (normalised).
    std::vector<GrblFault> triggered(long line_number, const std::string& text);

  private:
    std::vector<GrblFault> faults_;
    std::vector<int> match_counts_;
};

}  // namespace btf
