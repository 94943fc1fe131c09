#include "rig/grbl_sim_interpreter.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>

namespace btf {

namespace {

SimClock::duration seconds_d(double s) {
    return std::chrono::duration_cast<SimClock::duration>(std::chrono::duration<double>(s));
}

std::string coords(const std::vector<double>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.3f}", i ? "," : "", v[i]);
    return s;
}

constexpr std::string_view kGarbage = "\x01\xfe#%\x7f\xc3garbage\x02\r\n";

}  // namespace

SimInterpreter::SimInterpreter(const GrblSimulatorOptions& options, SimMachine& machine, Link link)
    : opt_(options), machine_(machine), link_(std::move(link)), faults_(options.faults) {
    machine_.set_listener({[this] { emit("ok"); },  // $H answers when the cycle is complete
                           [this](int code) { on_alarm(code); }});
}

// --- output -------------------------------------------------------------------------------

void SimInterpreter::emit(const std::string& line) {
    if (capturing_) {
        stalled_output_ += line + "\r\n";
        return;
    }
    link_.write(line + "\r\n");
}

void SimInterpreter::error(int code) {
    if (opt_.error_latch) latched_ = code;
    emit(fmt::format("error:{}", code));
}

void SimInterpreter::on_alarm(int code) {
    held_.reset();
    dwelling_ = false;
    emit(fmt::format("ALARM:{}", code));
    if (code == wire_code(GrblAlarm::HardLimit) || code == wire_code(GrblAlarm::SoftLimit)) {
        emit("[MSG:Reset to continue]");
        critical_ = true;
    }
}

void SimInterpreter::banner() {
    emit("");
    emit(opt_.banner);
    if (machine_.state() == GrblState::Alarm) emit("[MSG:'$H'|'$X' to unlock]");
}

void SimInterpreter::on_connect() {
    rx_.clear();
    banner();
}

std::string SimInterpreter::status_report(SimClock::time_point now) {
    std::string st = std::string(grbl_state_name(machine_.state()));
    if (machine_.state() == GrblState::Hold) st += fmt::format(":{}", machine_.hold_substate());
    auto p = machine_.position(now);
    bool wpos = machine_.reports_wpos();
    if (wpos)
        for (size_t i = 0; i < p.size(); ++i) p[i] -= machine_.work_offset()[i];
    std::string s =
        fmt::format("<{}|{}:{}|Bf:{},{}|FS:{:.0f},0", st, wpos ? "WPos" : "MPos", coords(p),
                    std::max(machine_.free_blocks(), 0),
                    opt_.rx_buffer_bytes - static_cast<int>(rx_.size()), machine_.speed(now));
    // Like GRBL: WCO and the overrides appear only in some reports (and accessories,
    // "A:", only with the overrides, right after they change).
    bool outputs_changed = machine_.outputs().take_changed();
    if (status_reports_ % 10 == 0) s += "|WCO:" + coords(machine_.work_offset());
    if (status_reports_ % 10 == 0 || outputs_changed) {
        s += "|Ov:100,100,100";
        std::string acc = machine_.outputs().accessories();
        if (!acc.empty()) s += "|A:" + acc;
    }
    ++status_reports_;
    return s + ">";
}

// --- bytes and lines ----------------------------------------------------------------------

void SimInterpreter::on_bytes(std::string_view bytes, SimClock::time_point now) {
    for (char byte : bytes) {
        unsigned char c = static_cast<unsigned char>(byte);
        if (c == '?') {
            if (!stalled_) link_.write(status_report(now) + "\r\n");
        } else if (c == '!') {
            machine_.feed_hold(now);
        } else if (c == '~') {
            machine_.resume(now);
        } else if (c == 0x18) {
            soft_reset();
        } else if (c >= 0x80) {
            // Extended real-time commands (overrides, jog cancel): accepted, no effect.
        } else if (rx_.size() < static_cast<size_t>(opt_.rx_buffer_bytes)) {
            rx_.push_back(byte);
        }  // else: receive buffer overflow, the byte is lost as on a real UART
    }
}

void SimInterpreter::soft_reset() {
    held_.reset();
    rx_.clear();
    dwelling_ = stalled_ = capturing_ = false;
    stalled_output_.clear();
    latched_ = 0;
    critical_ = false;
    absolute_ = true;
    motion_mode_ = 0;
    machine_.reset();
    banner();
}

bool SimInterpreter::blocked() const {
    return critical_ || stalled_ || held_.has_value() || dwelling_ ||
           machine_.state() == GrblState::Home;
}

void SimInterpreter::service(SimClock::time_point now) {
    if (dwelling_ && now >= dwell_until_) {
        dwelling_ = false;
        emit("ok");
    }
    if (stalled_ && now >= stall_until_) {
        stalled_ = false;
        link_.write(stalled_output_);
        stalled_output_.clear();
    }
    if (held_ && !critical_ && !stalled_) {
        auto [s, faults] = *held_;
        held_.reset();
        if (run_gcode(s, faults, now) == Outcome::Wait) held_.emplace(s, faults);
    }
    while (!blocked()) {
        auto eol = rx_.find_first_of("\r\n");
        if (eol == std::string::npos) break;
        std::string line = rx_.substr(0, eol);
        rx_.erase(0, eol + 1);
        on_line(line, now);
        machine_.update(now);
    }
}

std::optional<SimClock::time_point> SimInterpreter::next_event() const {
    std::optional<SimClock::time_point> next = machine_.next_event();
    auto earliest = [&](SimClock::time_point t) { next = next ? std::min(*next, t) : t; };
    if (dwelling_) earliest(dwell_until_);
    if (stalled_) earliest(stall_until_);
    return next;
}

// Faults that act before the line runs; false when the line gets no further (dropped, or
// answered with the injected error).
bool SimInterpreter::apply_line_faults(const std::vector<GrblFault>& faults,
                                       SimClock::time_point now) {
    for (const auto& f : faults) {
        switch (f.kind) {
            case GrblFault::Kind::Drop:
                rx_.clear();
                held_.reset();
                link_.drop();
                return false;
            case GrblFault::Kind::Garbage:
                link_.write(kGarbage);
                break;
            case GrblFault::Kind::Error:
                latched_ = 0;
                error(f.code);
                return false;
            case GrblFault::Kind::Stall:
                stalled_ = capturing_ = true;
                stall_until_ = now + seconds_d(f.seconds);
                break;
            default:
                break;
        }
    }
    return true;
}

void SimInterpreter::on_line(const std::string& raw, SimClock::time_point now) {
    std::string s = normalize_gcode_line(raw);
    if (s.empty()) {
        latched_ = 0;  // a blank line clears grblHAL's error latch
        emit("ok");
        return;
    }
    ++line_no_;
    auto faults = faults_.triggered(line_no_, s);
    if (!apply_line_faults(faults, now)) return;
    execute(s, faults, now);
    capturing_ = false;
}

void SimInterpreter::execute(const std::string& s, const std::vector<GrblFault>& faults,
                             SimClock::time_point now) {
    if (s[0] == '$') return run_system(s, faults, now);
    if (latched_) return error(latched_);
    if (run_gcode(s, faults, now) == Outcome::Wait) held_.emplace(s, faults);
}

// --- G-code -------------------------------------------------------------------------------

void SimInterpreter::set_outputs(const SimGcodeBlock& b) {
    if (b.coolant >= 0) machine_.outputs().coolant(b.coolant);
    if (b.aux >= 0) machine_.outputs().aux(static_cast<int>(*b.p), b.aux == 62 || b.aux == 64);
}

void SimInterpreter::queue_move(const SimGcodeBlock& b, int mode,
                                const std::vector<GrblFault>& faults, SimClock::time_point now) {
    const std::vector<double>& planned = machine_.planned();
    const std::vector<double>& wco = machine_.work_offset();
    SimBlock block;
    block.target = planned;
    for (auto [axis, v] : b.axes)
        block.target[axis] = b.g53 ? v : absolute_ ? v + wco[axis] : planned[axis] + v;
    block.rapid = mode == 0;
    block.feed_deg_per_min = feed_;
    block.queued = now;
    for (const auto& f : faults) {
        if (f.kind == GrblFault::Kind::Alarm) block.alarm_code = f.code;
        if (f.kind == GrblFault::Kind::LoseSteps) {
            auto axis = machine_.letters().find(f.axis);
            if (axis != std::string::npos) block.lose.emplace_back(axis, f.deg);
        }
    }
    machine_.queue_move(std::move(block));
    machine_.update(now);
}

SimInterpreter::Outcome SimInterpreter::run_gcode(const std::string& s,
                                                  const std::vector<GrblFault>& faults,
                                                  SimClock::time_point now) {
    if (machine_.state() == GrblState::Alarm) {
        error(GrblError::SystemGcLock);
        return Outcome::Done;
    }
    SimGcodeBlock b = parse_sim_gcode(s, machine_.letters());
    if (b.error) {
        error(*b.error);
        return Outcome::Done;
    }
    // Coolant, aux-at-once and dwell wait for the motion; a move waits for a planner block.
    bool sync = b.g4 || b.coolant >= 0 || b.aux == 62 || b.aux == 63;
    if (sync && machine_.busy()) return Outcome::Wait;
    bool moves = !b.axes.empty();
    if (moves && machine_.free_blocks() <= 0) return Outcome::Wait;
    int mode = b.motion >= 0 ? b.motion : motion_mode_;
    if (moves && mode == 1 && !b.f && feed_ <= 0) {
        error(GrblError::GcodeUndefinedFeedRate);
        return Outcome::Done;
    }
    // Execute in GRBL's order: feed, coolant, aux, dwell, distance mode, motion.
    if (b.f) feed_ = *b.f;
    set_outputs(b);
    if (b.distance >= 0) absolute_ = b.distance == 90;
    if (b.motion >= 0) motion_mode_ = b.motion;
    if (moves) {
        queue_move(b, mode, faults, now);
    } else {
        for (const auto& f : faults)
            if (f.kind == GrblFault::Kind::Alarm) {
                machine_.raise_alarm(f.code, now);
                return Outcome::Done;
            }
    }
    if (b.g4) {
        dwelling_ = true;
        dwell_until_ = now + seconds_d(*b.p / machine_.time_scale());
        return Outcome::Done;  // answered when the dwell ends
    }
    emit("ok");
    return Outcome::Done;
}

// --- '$' commands -------------------------------------------------------------------------

void SimInterpreter::report_build_info() {
    auto b = parse_banner(opt_.banner);
    emit(fmt::format("[VER:{}.20240101:btfkit simulator]", b ? b->version : "1.1f"));
    emit(fmt::format("[OPT:V,{},{}]", machine_.planner_blocks(), opt_.rx_buffer_bytes));
    emit(fmt::format("[AXS:{}:{}]", machine_.axis_count(), machine_.letters()));
    if (opt_.banner.starts_with("GrblHAL")) emit("[FIRMWARE:grblHAL]");
}

// $H: answered with ok when the cycle completes (or with the alarm it raises).
void SimInterpreter::home(const std::vector<GrblFault>& faults, SimClock::time_point now) {
    if (!machine_.homing_enabled()) return error(GrblError::SettingDisabled);
    if (!machine_.idle_or_alarm() || machine_.busy()) return error(GrblError::IdleError);
    int alarm_code = 0;
    for (const auto& f : faults)
        if (f.kind == GrblFault::Kind::Alarm) alarm_code = f.code;
    machine_.queue_homing(alarm_code, now);
    machine_.update(now);
}

// "$N=value"; false (with the error sent) when it is refused.
bool SimInterpreter::set_setting(const std::string& s) {
    auto eq = s.find('=');
    char* end = nullptr;
    long k = std::strtol(s.c_str() + 1, &end, 10);
    if (end != s.c_str() + eq || !machine_.has_setting(static_cast<int>(k))) {
        error(GrblError::InvalidStatement);
        return false;
    }
    std::string v = s.substr(eq + 1);
    double d = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0') {
        error(GrblError::BadNumberFormat);
        return false;
    }
    if (!machine_.idle_or_alarm()) {
        error(GrblError::IdleError);
        return false;
    }
    machine_.set_setting(static_cast<int>(k), d);
    return true;
}

void SimInterpreter::run_system(const std::string& s, const std::vector<GrblFault>& faults,
                                SimClock::time_point now) {
    latched_ = 0;  // grblHAL: a '$' command clears the error latch
    if (s == "$") {
        emit("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
    } else if (s == "$$") {
        for (const std::string& line : machine_.settings_report()) emit(line);
    } else if (s == "$I") {
        report_build_info();
    } else if (s == "$G") {
        emit(fmt::format("[GC:G{} G54 G17 G21 G{} G94 M5 M{} T0 F{} S0]", motion_mode_,
                         absolute_ ? 90 : 91, machine_.outputs().flood() ? 8 : 9, feed_));
    } else if (s == "$#") {
        emit("[G54:" + coords(machine_.work_offset()) + "]");
    } else if (s == "$H") {
        home(faults, now);
        return;
    } else if (s == "$X") {
        if (machine_.unlock()) emit("[MSG:Caution: Unlocked]");
    } else if (s.size() > 2 && s[1] >= '0' && s[1] <= '9' && s.find('=') != std::string::npos) {
        if (!set_setting(s)) return;
    } else {
        return error(GrblError::InvalidStatement);
    }
    emit("ok");
}

}  // namespace btf
