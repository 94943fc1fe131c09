// The GRBL 1.1 / grblHAL line protocol as pure functions: classify and parse each line a
// controller sends (ok, error:N, ALARM:N, <status reports>, [MSG:..] and other bracketed
// feedback, $N=value settings, welcome banners); the codes of error:N and ALARM:N, with their
// meaning in words, are in rig/grbl_codes.h.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rig/grbl_codes.h"

namespace btf {

/// Machine states of a GRBL 1.1 status report (grblHAL adds Tool).
enum class GrblState { Idle, Run, Hold, Jog, Alarm, Door, Check, Home, Sleep, Tool, Unknown };
std::string_view grbl_state_name(GrblState);

/// One `<...>` real-time status report. Optional fields are present only when reported.
struct GrblStatus {
    GrblState state = GrblState::Unknown;
    int substate = -1;                         ///< Hold:0/1, Door:0..3; -1 when absent
    std::vector<double> mpos, wpos, wco;       ///< empty when absent
    std::optional<double> feed;                ///< F: or the first value of FS:
    std::optional<double> spindle;             ///< second value of FS:
    std::optional<int> planner_free;           ///< Bf: free planner blocks
    std::optional<int> rx_free;                ///< Bf: free receive-buffer bytes
    std::optional<long> line_number;           ///< Ln:
    std::string pins;                          ///< Pn: letters of active input pins (XYZPDHRS...)
    std::vector<int> overrides;                ///< Ov: feed, rapid, spindle percentages
    std::string accessories;                   ///< A: S, C (spindle), F (flood), M (mist)
    bool has_accessories = false;              ///< an A: field was present (absent means all off)
    std::map<std::string, std::string> extra;  ///< other fields (grblHAL: WCS, H, T, ...)
};

/// A welcome banner: "Grbl 1.1h ['$' for help]" or "GrblHAL 1.1f ['$' or '$HELP' for help]".
struct GrblBanner {
    std::string firmware;  ///< "Grbl" or "GrblHAL" (as printed)
    std::string version;   ///< "1.1h"
    bool grblhal() const { return firmware == "GrblHAL" || firmware == "grblHAL"; }
};

/// A bracketed feedback line "[TAG:body]" (MSG, GC, VER, OPT, HLP, echo, PRB, G54, ...).
struct GrblFeedback {
    std::string tag;
    std::string body;
};

/// A "$N=value" setting line.
struct GrblSetting {
    int number = 0;
    std::string value;
    std::optional<double> number_value() const;
};

/// What a controller line is.
enum class GrblLineKind { Empty, Ok, Error, Alarm, Status, Feedback, Setting, Banner, Unknown };

/// A classified line with its parsed payload (only the member for `kind` is meaningful).
struct GrblLine {
    GrblLineKind kind = GrblLineKind::Unknown;
    std::string text;  ///< the raw line
    int code = 0;      ///< for Error and Alarm
    GrblStatus status;
    GrblFeedback feedback;
    GrblSetting setting;
    GrblBanner banner;
};

bool parse_ok(std::string_view line);
/// "error:N" → N.
std::optional<int> parse_error(std::string_view line);
/// "ALARM:N" → N.
std::optional<int> parse_alarm(std::string_view line);
/// "<State|Field:..|...>"; nullopt when malformed (garbage is not a status).
std::optional<GrblStatus> parse_status_report(std::string_view line);
std::optional<GrblFeedback> parse_feedback(std::string_view line);
std::optional<GrblSetting> parse_setting(std::string_view line);
std::optional<GrblBanner> parse_banner(std::string_view line);
/// Classifies any line; never throws.
GrblLine parse_grbl_line(std::string_view line);

/// Options of a "[OPT:...]" line: "V,15,128" or grblHAL "VNMSL,35,1024,3,0".
struct GrblBuildOptions {
    std::string codes;
    std::optional<int> planner_blocks, rx_buffer_bytes;
};
std::optional<GrblBuildOptions> parse_build_options(std::string_view opt_body);

}  // namespace btf
