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
constexpr double kMmPerInch = 25.4;

// What each firmware prints (report.c, messages.c).
constexpr std::string_view kGrblBanner = "Grbl 1.1h ['$' for help]";
constexpr std::string_view kHalBanner = "GrblHAL 1.1f ['$' or '$HELP' for help]";
constexpr std::string_view kGrblHelp =
    "[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]";
constexpr std::string_view kHalHelp =
    "[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H $B ~ ! ? ctrl-x]";
constexpr std::string_view kLockHint = "[MSG:'$H'|'$X' to unlock]";

// grblHAL's codes beyond GRBL's tables (alarms.h, errors.h of grblHAL/core).
constexpr int kHalAlarmHomingRequired = 11;
constexpr int kHalErrorHomingRequired = 46;
constexpr int kHalErrorCriticalEvent = 79;

// Real-time bytes (GRBL 1.1 config.h CMD_*, grblHAL's extended ones).
constexpr unsigned char kSafetyDoor = 0x84, kJogCancel = 0x85;
constexpr unsigned char kHalStatus = 0x80, kHalCycleStart = 0x81, kHalFeedHold = 0x82,
                        kHalStatusAll = 0x87;

// report.c: WCO and overrides refresh every 10 reports when idle, 30 and 20 when busy.
constexpr int kWcoIdle = 10, kWcoBusy = 30, kOvrIdle = 10, kOvrBusy = 20;

}  // namespace

SimInterpreter::SimInterpreter(const GrblSimulatorOptions& options, SimMachine& machine, Link link)
    : opt_(options),
      flavor_(options.flavor),
      reset_on_connect_(options.reset_on_connect.value_or(options.flavor == GrblFlavor::Grbl11)),
      machine_(machine),
      link_(std::move(link)),
      faults_(options.faults) {
    int rx = options.rx_buffer_bytes > 0 ? options.rx_buffer_bytes : grbl() ? 128 : 1024;
    // GRBL's ring buffer holds all 128 bytes; grblHAL's holds one less than it reports.
    rx_reported_ = rx;
    rx_capacity_ = static_cast<size_t>(grbl() ? rx : rx - 1);
    machine_.set_listener({[this] { on_homing_done(); }, [this](int code) { on_alarm(code); }});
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
    if (!grbl()) latched_ = code;
    emit(fmt::format("error:{}", code));
}

void SimInterpreter::on_alarm(int code) {
    held_.reset();
    dwelling_ = limit_pending_ = false;
    alarm_ = code;
    if (homing_) {
        // A failed homing cycle resets the board: GRBL answers the $H line, then the banner.
        homing_ = report_pending_ = false;
        emit(fmt::format("ALARM:{}", code));
        if (grbl()) emit("ok");
        clear_line_state();
        startup_messages(false);
        return;
    }
    emit(fmt::format("ALARM:{}", code));
    if (code == wire_code(GrblAlarm::HardLimit) || code == wire_code(GrblAlarm::SoftLimit)) {
        emit("[MSG:Reset to continue]");
        critical_ = true;
        rx_.clear();
    }
}

void SimInterpreter::on_homing_done() {
    homing_ = false;
    report_homed_ = true;
    alarm_ = 0;
    if (report_pending_) {
        // The '?' that came during the cycle is answered now, still in the Home state.
        report_pending_ = false;
        emit(status_report(SimClock::now(), true));
    }
    if (!grbl()) emit("[MSG:]");  // grblHAL's empty message ends the cycle
    emit("ok");
}

void SimInterpreter::startup_messages(bool cold) {
    emit("");
    emit(std::string(grbl() ? kGrblBanner : kHalBanner));
    if (!grbl()) {
        // protocol.c: with "homing on startup required" the lock comes back after a reset
        // too, unless "override locks" ($22 bit 6) lets $X lift it.
        bool override_locks = machine_.bits(22) & 64u;
        if (machine_.homing_init_lock() && (cold || !override_locks)) {
            // The ALARM line comes when the alarm is raised, not again after a reset.
            if (cold || alarm_ != kHalAlarmHomingRequired)
                emit(fmt::format("ALARM:{}", kHalAlarmHomingRequired));
            machine_.lock_in_alarm();
            alarm_ = kHalAlarmHomingRequired;
            emit("[MSG:Homing cycle required]");
            return;
        }
    }
    if (machine_.state() == GrblState::Alarm) emit(std::string(kLockHint));
}

void SimInterpreter::boot() {
    // An Arduino's boot is what the first open sees: it resets the board then.
    if (!reset_on_connect_) startup_messages(true);
}

void SimInterpreter::clear_line_state() {
    held_.reset();
    rx_.clear();
    dwelling_ = stalled_ = capturing_ = false;
    stalled_output_.clear();
    latched_ = 0;
    critical_ = limit_pending_ = limit_line_ = homing_ = report_pending_ = false;
    absolute_ = true;
    inches_ = false;
    motion_mode_ = 0;
    feed_ = rpm_ = 0;
    wco_counter_ = ovr_counter_ = 0;
    wco_delayed_ = show_accessories_ = false;
    first_report_ = true;
    last_eol_ = 0;
}

void SimInterpreter::power_up(SimClock::time_point now) {
    machine_.power_up(now);
    clear_line_state();
    report_homed_ = false;
    alarm_ = 0;
    startup_messages(true);
}

void SimInterpreter::on_connect(SimClock::time_point now) {
    rx_.clear();
    if (reset_on_connect_) power_up(now);
}

// --- status reports -----------------------------------------------------------------------

std::string SimInterpreter::status_report(SimClock::time_point now, bool homing) {
    GrblState state = homing ? GrblState::Home : machine_.state();
    unsigned mask = machine_.bits(10);
    std::string s = fmt::format("<{}", grbl_state_name(state));
    if (state == GrblState::Hold || state == GrblState::Door)
        s += fmt::format(":{}", machine_.substate());
    if (state == GrblState::Alarm && !grbl() && (mask & 1024u) && alarm_)
        s += fmt::format(":{}", alarm_);  // grblHAL's "alarm substatus" bit
    auto p = machine_.position(now);
    bool wpos = machine_.reports_wpos();
    if (wpos)
        for (size_t i = 0; i < p.size(); ++i) p[i] -= machine_.work_offset()[i];
    s += fmt::format("|{}:{}", wpos ? "WPos" : "MPos", coords(p));
    if (mask & 2u)
        s += fmt::format("|Bf:{},{}", std::max(machine_.free_blocks(), 0),
                         rx_reported_ - static_cast<int>(rx_.size()) - (grbl() ? 0 : 1));
    if (grbl() || (mask & 8u))
        s +=
            fmt::format("|FS:{:.0f},{:.0f}", machine_.speed(now), machine_.outputs().spindle_rpm());
    if ((grbl() || (mask & 16u)) && machine_.door_ajar()) s += "|Pn:D";

    bool busy = state == GrblState::Home || state == GrblState::Run || state == GrblState::Hold ||
                state == GrblState::Jog || state == GrblState::Door;
    if (machine_.outputs().take_changed()) {
        // GRBL shows the overrides and the accessories right after a change; grblHAL only
        // the accessories (an empty "A:" once all are off).
        if (grbl()) ovr_counter_ = 0;
        show_accessories_ = true;
    }
    std::string acc = machine_.outputs().accessories();
    if (grbl()) {
        // report.c (1.1h): WCO when its counter runs out, the overrides one report later.
        if (wco_counter_ > 0) {
            --wco_counter_;
        } else {
            wco_counter_ = (busy ? kWcoBusy : kWcoIdle) - 1;
            if (ovr_counter_ == 0) ovr_counter_ = 1;
            s += fmt::format("|WCO:{}", coords(machine_.work_offset()));
        }
        if (ovr_counter_ > 0) {
            --ovr_counter_;
        } else {
            ovr_counter_ = (busy ? kOvrBusy : kOvrIdle) - 1;
            s += "|Ov:100,100,100";
            if (!acc.empty()) s += fmt::format("|A:{}", acc);
        }
        show_accessories_ = false;
        return s + ">";
    }
    // grblHAL (report.c): the overrides first, WCO in the next report when both are due;
    // accessories after a change; H: (homed) after a homing cycle or $G.
    bool ov = false, wco = false;
    if (mask & 64u) {
        ov = ovr_counter_ == 0;
        ovr_counter_ = ov ? (busy ? kOvrBusy : kOvrIdle) - 1 : ovr_counter_ - 1;
    }
    if (mask & 32u) {
        if (wco_counter_ == 0 || wco_delayed_) {
            wco_counter_ = (busy ? kWcoBusy : kWcoIdle) - 1;
            wco = !ov;
            wco_delayed_ = ov;
        } else {
            --wco_counter_;
        }
    }
    if (wco) s += fmt::format("|WCO:{}", coords(machine_.work_offset()));
    if (ov) s += "|Ov:100,100,100";
    if ((ov && (!acc.empty() || first_report_)) || show_accessories_)
        s += fmt::format("|A:{}", acc);
    show_accessories_ = false;
    if (report_homed_) s += homed_field();
    report_homed_ = false;
    if (ov && first_report_) s += "|TLR:0";
    first_report_ = false;
    return s + ">";
}

// grblHAL's H: whether every axis of a homing cycle is homed (and with $22 bit 1, which).
std::string SimInterpreter::homed_field() const {
    if (!machine_.homing_mask() && !(machine_.bits(22) & 2u)) return "";
    unsigned need =
        machine_.homing_mask() ? machine_.homing_mask() : (1u << machine_.axis_count()) - 1;
    std::string h = fmt::format("|H:{}", (machine_.homed_mask() & need) == need ? 1 : 0);
    if (machine_.bits(22) & 2u) h += fmt::format(",{}", machine_.homed_mask());
    return h;
}

std::string SimInterpreter::full_report(SimClock::time_point now) {
    GrblState state = machine_.state();
    std::string s = fmt::format("<{}", grbl_state_name(state));
    if (state == GrblState::Hold || state == GrblState::Door)
        s += fmt::format(":{}", machine_.substate());
    if (state == GrblState::Alarm && alarm_) s += fmt::format(":{}", alarm_);
    auto p = machine_.position(now);
    bool wpos = machine_.reports_wpos();
    if (wpos)
        for (size_t i = 0; i < p.size(); ++i) p[i] -= machine_.work_offset()[i];
    s += fmt::format("|{}:{}|Bf:{},{}|FS:{:.0f},{:.0f}", wpos ? "WPos" : "MPos", coords(p),
                     std::max(machine_.free_blocks(), 0),
                     rx_reported_ - static_cast<int>(rx_.size()) - 1, machine_.speed(now),
                     machine_.outputs().spindle_rpm());
    if (machine_.door_ajar()) s += "|Pn:D";
    s += fmt::format("|WCO:{}|WCS:G54|Ov:100,100,100|A:{}|Sc:|MPG:0{}|T:0|P:0|TLR:0|FW:grblHAL",
                     coords(machine_.work_offset()), machine_.outputs().accessories(),
                     homed_field());
    if (critical_) s += "|$C:1";
    return s + ">";
}

void SimInterpreter::answer_status(SimClock::time_point now) {
    if (stalled_) return;
    if (critical_ && grbl()) return;  // GRBL's critical loop serves nothing but reset
    if (homing_ && (grbl() || !(machine_.bits(10) & 4096u))) {
        report_pending_ = true;  // answered when the cycle ends
        return;
    }
    link_.write(status_report(now) + "\r\n");
}

// --- bytes and lines ----------------------------------------------------------------------

void SimInterpreter::realtime(unsigned char c, SimClock::time_point now) {
    bool hal = !grbl();
    if (critical_ && grbl() && c != 0x18) return;
    if (hal && c == kHalStatusAll) {
        if (!stalled_) link_.write(full_report(now) + "\r\n");
    } else if (c == '?' || (hal && c == kHalStatus)) {
        answer_status(now);
    } else if (c == '!' || (hal && c == kHalFeedHold)) {
        machine_.feed_hold(now);
    } else if (c == '~' || (hal && c == kHalCycleStart)) {
        if (machine_.cycle_start(now) && hal) emit("[MSG:]");
    } else if (c == 0x18) {
        soft_reset(now);
    } else if (c == kJogCancel) {
        machine_.jog_cancel(now);
    } else if (c == kSafetyDoor) {
        door(true, now);  // a door that opens and closes at once: Door:0 once stopped
        door(false, now);
    }
    // Other extended bytes (overrides): accepted, no effect.
}

void SimInterpreter::door(bool open, SimClock::time_point now) {
    machine_.door(open, now);
}

void SimInterpreter::on_bytes(std::string_view bytes, SimClock::time_point now) {
    // '?' sets a flag the firmware serves once: a burst of them gets one report.
    bool report = false;
    for (char byte : bytes) {
        unsigned char c = static_cast<unsigned char>(byte);
        if (c == '?' || (!grbl() && c == kHalStatus)) {
            report = true;
        } else if (c == '!' || c == '~' || c == 0x18 || c >= 0x80) {
            realtime(c, now);
        } else if (rx_.size() < rx_capacity_) {
            rx_.push_back(byte);
        }  // else: receive buffer overflow, the byte is lost as on a real UART
    }
    if (report) realtime('?', now);
}

void SimInterpreter::soft_reset(SimClock::time_point now) {
    bool owes = limit_line_ || held_.has_value() || dwelling_ || homing_ || limit_pending_;
    int alarm = machine_.reset(now);
    if (alarm) {
        alarm_ = alarm;
        emit(fmt::format("ALARM:{}", alarm));
    }
    // GRBL returns from the line it was executing and answers it; grblHAL does not.
    if (owes && grbl()) emit("ok");
    clear_line_state();
    startup_messages(false);
}

bool SimInterpreter::blocked() const {
    return (critical_ && grbl()) || stalled_ || held_.has_value() || dwelling_ || homing_ ||
           limit_pending_;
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
    if (limit_pending_ && !machine_.moving()) {
        // The hold has stopped the motion: now the soft limit alarm, the position kept.
        limit_pending_ = false;
        limit_line_ = true;
        machine_.raise_alarm(wire_code(GrblAlarm::SoftLimit), now);
    }
    if (held_ && !critical_ && !stalled_) {
        auto [s, faults] = *held_;
        held_.reset();
        if (run_line(s, faults, now) == Outcome::Wait) held_.emplace(s, faults);
    }
    while (!blocked()) {
        auto eol = rx_.find_first_of("\r\n");
        if (eol == std::string::npos) break;
        std::string line = rx_.substr(0, eol);
        char end = rx_[eol];
        rx_.erase(0, eol + 1);
        // GRBL ends a line at CR and at LF: "G4 P0\r\n" is answered twice. grblHAL takes a
        // CR LF pair as one end, except after a G-code line that failed.
        if (!grbl()) {
            bool blank = line.find_first_not_of(" \t") == std::string::npos;
            if (blank && last_eol_ && last_eol_ != end) {
                last_eol_ = 0;
                continue;
            }
            last_eol_ = end;
        }
        gcode_failed_ = false;
        on_line(line, now);
        if (gcode_failed_) last_eol_ = 0;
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
bool SimInterpreter::apply_line_faults(const Faults& faults, SimClock::time_point now) {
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
    if (critical_)
        execute_critical(s, faults, now);
    else
        execute(s, faults, now);
    capturing_ = false;
}

// grblHAL's critical-event loop still reads lines: a few reporting '$' commands run, other
// '$' commands are refused (error:79), G-code is locked out (error:9).
void SimInterpreter::execute_critical(const std::string& s, const Faults& faults,
                                      SimClock::time_point now) {
    if (s[0] != '$') return error(GrblError::SystemGcLock);
    static const std::vector<std::string> allowed = {"$", "$$", "$#", "$G", "$I", "$N"};
    if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
        return error(kHalErrorCriticalEvent);
    run_system(s, faults, now);
}

void SimInterpreter::execute(const std::string& s, const Faults& faults, SimClock::time_point now) {
    if (s[0] == '$' && !s.starts_with("$J=")) return run_system(s, faults, now);
    if (s[0] == '$') latched_ = 0;  // a '$' line sets grblHAL's latch to its own result
    if (s[0] != '$') {
        GrblState st = machine_.state();
        if (st == GrblState::Alarm || st == GrblState::Jog) return error(GrblError::SystemGcLock);
        if (latched_) return error(latched_);
    }
    if (run_line(s, faults, now) == Outcome::Wait) held_.emplace(s, faults);
}

SimInterpreter::Outcome SimInterpreter::run_line(const std::string& s, const Faults& faults,
                                                 SimClock::time_point now) {
    return s.starts_with("$J=") ? run_jog(s, now) : run_gcode(s, faults, now);
}

// --- G-code -------------------------------------------------------------------------------

void SimInterpreter::set_outputs(const SimGcodeBlock& b) {
    SimOutputs& out = machine_.outputs();
    // An S word alone changes the speed of a running spindle.
    if (b.spindle >= 0 || b.s) out.spindle(b.spindle >= 0 ? b.spindle : out.spindle_mode(), rpm_);
    if (b.coolant >= 0) out.coolant(b.coolant);
    if (b.aux >= 0) out.aux(static_cast<int>(*b.p), b.aux == 62 || b.aux == 64);
}

std::vector<double> SimInterpreter::target_of(const SimGcodeBlock& b, bool absolute,
                                              double unit) const {
    const std::vector<double>& planned = machine_.planned();
    const std::vector<double>& wco = machine_.work_offset();
    std::vector<double> target = planned;
    for (auto [axis, v] : b.axes) {
        double d = v * unit;
        target[axis] = b.g53 ? d : absolute ? d + wco[axis] : planned[axis] + d;
    }
    return target;
}

// limits.c limits_soft_check: a target outside the travel holds a running machine, waits for
// it to stop, then raises ALARM:2 (the critical lock); from rest it raises it at once. The
// line is answered only after the reset (GRBL).
bool SimInterpreter::refuse_soft_limit(const std::vector<double>& target,
                                       SimClock::time_point now) {
    if (!machine_.bits(20) || !machine_.outside_travel(target)) return false;
    if (machine_.state() == GrblState::Run) {
        machine_.feed_hold(now);
        limit_pending_ = true;
    } else {
        limit_line_ = true;
        machine_.raise_alarm(wire_code(GrblAlarm::SoftLimit), now);
    }
    return true;
}

void SimInterpreter::queue_move(std::vector<double> target, bool rapid, const Faults& faults,
                                SimClock::time_point now) {
    SimBlock block;
    block.target = std::move(target);
    block.rapid = rapid;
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

SimInterpreter::Outcome SimInterpreter::run_gcode(const std::string& s, const Faults& faults,
                                                  SimClock::time_point now) {
    // Both firmwares answer a line that comes during a hold only once it is resumed.
    GrblState st = machine_.state();
    if (st == GrblState::Hold || st == GrblState::Door) return Outcome::Wait;
    SimGcodeBlock b = parse_sim_gcode(s, machine_.letters(), flavor_);
    if (b.error) {
        gcode_failed_ = true;
        error(*b.error);
        return Outcome::Done;
    }
    // Spindle, coolant, aux-at-once and dwell wait for the motion; a move waits for a
    // planner block.
    bool sync = b.g4 || b.coolant >= 0 || b.spindle >= 0 || b.aux == 62 || b.aux == 63;
    if (sync && machine_.busy()) return Outcome::Wait;
    bool moves = !b.axes.empty();
    if (moves && machine_.free_blocks() <= 0) return Outcome::Wait;
    int mode = b.motion >= 0 ? b.motion : motion_mode_;
    double unit = (b.units >= 0 ? b.units == 20 : inches_) ? kMmPerInch : 1.0;
    if (moves && mode == 1 && !b.f && feed_ <= 0) {
        gcode_failed_ = true;
        error(GrblError::GcodeUndefinedFeedRate);
        return Outcome::Done;
    }
    std::vector<double> target;
    if (moves) {
        target = target_of(b, b.distance >= 0 ? b.distance == 90 : absolute_, unit);
        if (refuse_soft_limit(target, now)) return Outcome::Done;
    }
    // Execute in GRBL's order: feed, spindle, coolant, aux, dwell, units, distance, motion.
    if (b.f) feed_ = *b.f * unit;
    if (b.s) rpm_ = *b.s;
    set_outputs(b);
    if (b.units >= 0) inches_ = b.units == 20;
    if (b.distance >= 0) absolute_ = b.distance == 90;
    if (b.motion >= 0) motion_mode_ = b.motion;
    if (moves) {
        queue_move(std::move(target), mode == 0, faults, now);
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

// $J=: jog.c / gcode.c. Runs only from Idle or Jog; waits while a jog cancel ramps down;
// the G-code parser's modes are not changed; soft limits refuse it (error:15) instead of
// raising an alarm (grblHAL's $40 clips it to the travel instead).
SimInterpreter::Outcome SimInterpreter::run_jog(const std::string& s, SimClock::time_point now) {
    if (machine_.cancelling_jog()) return Outcome::Wait;
    GrblState st = machine_.state();
    if (st != GrblState::Idle && st != GrblState::Jog) {
        error(GrblError::IdleError);
        return Outcome::Done;
    }
    SimGcodeBlock b = parse_sim_jog(s.substr(3), machine_.letters(), flavor_);
    if (b.error) {
        error(*b.error);
        return Outcome::Done;
    }
    if (machine_.free_blocks() <= 0) return Outcome::Wait;
    double unit = (b.units >= 0 ? b.units == 20 : inches_) ? kMmPerInch : 1.0;
    std::vector<double> target = target_of(b, b.distance >= 0 ? b.distance == 90 : absolute_, unit);
    if (!grbl() && machine_.bits(40)) {
        target = machine_.clamp_to_travel(target);
    } else if (machine_.bits(20) && machine_.outside_travel(target)) {
        error(GrblError::TravelExceeded);
        return Outcome::Done;
    }
    SimBlock block;
    block.target = std::move(target);
    block.rapid = false;
    block.jog = true;
    block.feed_deg_per_min = *b.f * unit;
    block.queued = now;
    machine_.queue_move(std::move(block));
    machine_.update(now);
    emit("ok");
    return Outcome::Done;
}

// --- '$' commands -------------------------------------------------------------------------

void SimInterpreter::report_build_info() {
    std::string letters = machine_.letters();
    if (grbl()) {
        emit("[VER:1.1h.20190825:]");
        emit(fmt::format("[OPT:V,{},{}]", machine_.planner_blocks(), rx_reported_));
        return;
    }
    unsigned homing = machine_.bits(22);
    std::string opt = "VNM";
    if (homing & 8u) opt += 'Z';
    if (homing & 2u) opt += 'H';
    if (!(homing & 4u)) opt += 'L';
    opt += '+';
    emit("[VER:1.1f.20260817:]");
    emit(fmt::format("[OPT:{},{},{},{},0]", opt, machine_.planner_blocks(), rx_reported_,
                     machine_.axis_count()));
    emit(fmt::format("[AXS:{}:{}]", machine_.axis_count(), letters));
    emit(fmt::format("[NEWOPT:ENUMS,RT+,{}TC,SED]", (homing & 1u) ? "HOME," : ""));
    emit("[FIRMWARE:grblHAL]");
    emit("[SIGNALS:D]");
    emit("[NVS STORAGE:*EEPROM]");
    emit("[DRIVER:btfkit simulator]");
}

void SimInterpreter::report_ngc_parameters() {
    size_t n = machine_.axis_count();
    std::vector<double> zero(n, 0.0);
    emit(fmt::format("[G54:{}]", coords(machine_.work_offset())));
    for (const char* g : {"G55", "G56", "G57", "G58", "G59"})
        emit(fmt::format("[{}:{}]", g, coords(zero)));
    if (!grbl())
        for (const char* g : {"G59.1", "G59.2", "G59.3"})
            emit(fmt::format("[{}:{}]", g, coords(zero)));
    for (const char* g : {"G28", "G30", "G92"}) emit(fmt::format("[{}:{}]", g, coords(zero)));
    // grblHAL: where homing left each axis, and which axes are homed.
    if (!grbl())
        emit(fmt::format("[HOME:{}:{}]", coords(machine_.home_position()), machine_.homed_mask()));
    // GRBL's tool length offset is one number (Z); grblHAL's has one per axis.
    emit(grbl() ? "[TLO:0.000]" : fmt::format("[TLO:{}]", coords(zero)));
    emit(fmt::format("[PRB:{}:0]", coords(zero)));
}

void SimInterpreter::report_gcode_modes() {
    const SimOutputs& out = machine_.outputs();
    std::string coolant = out.mist() && out.flood() ? "M7 M8"
                          : out.mist()              ? "M7"
                          : out.flood()             ? "M8"
                                                    : "M9";
    std::string common = fmt::format("G{} G54 G17 G{} G{} G94", motion_mode_, inches_ ? 20 : 21,
                                     absolute_ ? 90 : 91);
    double feed = inches_ ? feed_ / kMmPerInch : feed_;
    if (grbl())
        emit(fmt::format("[GC:{} M{} {} T0 F{:.0f} S{:.0f}]", common, out.spindle_mode(), coolant,
                         feed, rpm_));
    else
        emit(fmt::format("[GC:{} G40 G49 G98 G50 M{} {} T0 F{:.0f} S{:.0f}.]", common,
                         out.spindle_mode(), coolant, feed, rpm_));
}

// $H: answered with ok when the cycle completes (or with the alarm it raises).
void SimInterpreter::home(const Faults& faults, SimClock::time_point now, unsigned axes) {
    if (!machine_.idle_or_alarm() || machine_.busy()) return error(GrblError::IdleError);
    if (!machine_.homing_enabled() || (!grbl() && !machine_.homing_mask()))
        return error(GrblError::SettingDisabled);
    if (machine_.door_ajar()) return error(GrblError::CheckDoor);
    int alarm_code = 0;
    for (const auto& f : faults)
        if (f.kind == GrblFault::Kind::Alarm) alarm_code = f.code;
    homing_ = true;
    report_pending_ = false;
    // grblHAL without "report when homing" ($10 bit 12) pushes one report as it starts.
    if (!grbl() && !(machine_.bits(10) & 4096u)) link_.write(status_report(now, true) + "\r\n");
    machine_.queue_homing(alarm_code, now, axes);
    machine_.update(now);
}

void SimInterpreter::unlock() {
    if (machine_.state() != GrblState::Alarm) return emit("ok");
    if (machine_.door_ajar()) return error(GrblError::CheckDoor);
    if (!grbl() && machine_.homing_init_lock() && !(machine_.bits(22) & 64u))
        return error(kHalErrorHomingRequired);
    machine_.unlock();
    alarm_ = 0;
    emit("[MSG:Caution: Unlocked]");
    emit("ok");
}

// "$N=value": the settings' own checks, after the state's.
void SimInterpreter::store_setting(const std::string& s) {
    auto eq = s.find('=');
    char* end = nullptr;
    long n = std::strtol(s.c_str() + 1, &end, 10);
    if (end != s.c_str() + eq || n < 0 || (grbl() && n > 255))
        return error(GrblError::InvalidStatement);
    if (!machine_.idle_or_alarm()) return error(GrblError::IdleError);
    if (int code = machine_.settings().store(static_cast<int>(n), s.substr(eq + 1)))
        return error(code);
    emit("ok");
}

void SimInterpreter::run_system(const std::string& s, const Faults& faults,
                                SimClock::time_point now) {
    latched_ = 0;  // grblHAL: a '$' command sets the latch to its own result
    GrblState st = machine_.state();
    bool idle_or_alarm = machine_.idle_or_alarm();
    if (s == "$") {
        emit(std::string(grbl() ? kGrblHelp : kHalHelp));
    } else if (s == "$$") {
        if (st == GrblState::Run || st == GrblState::Hold) return error(GrblError::IdleError);
        for (const std::string& line : machine_.settings().report()) emit(line);
    } else if (s == "$G") {
        report_gcode_modes();
        if (!grbl()) report_homed_ = true;
    } else if (s == "$I" || s == "$#" || s == "$N") {
        // GRBL runs these from Idle or Alarm only.
        if (grbl() && !idle_or_alarm) return error(GrblError::IdleError);
        if (s == "$I") report_build_info();
        if (s == "$#") report_ngc_parameters();
        if (s == "$N")
            for (int i = 0; i < 2; ++i) emit(fmt::format("$N{}=", i));
    } else if (s == "$H") {
        return home(faults, now);
    } else if (s.starts_with("$H")) {
        // "$HX": grblHAL homes single axes with $22 bit 1; GRBL 1.1h (default build) has none.
        if (grbl()) return error(GrblError::InvalidStatement);
        if (!(machine_.bits(22) & 2u)) return error(GrblError::SettingDisabled);
        unsigned axes = 0;
        for (char c : s.substr(2)) {
            auto i = machine_.letters().find(c);
            if (i == std::string::npos) return error(GrblError::InvalidStatement);
            axes |= 1u << i;
        }
        return home(faults, now, axes);
    } else if (s == "$RST=$" || s == "$RST=#" || s == "$RST=*") {
        if (!idle_or_alarm) return error(GrblError::IdleError);
        if (s != "$RST=#") machine_.settings().restore_defaults();
        emit("[MSG:Restoring defaults]");
        emit("ok");
        return soft_reset(now);
    } else if (s == "$X") {
        return unlock();
    } else if (s.starts_with("$J")) {
        return error(GrblError::InvalidStatement);  // "$J" without its '='
    } else if (s.size() > 1 && std::isdigit(static_cast<unsigned char>(s[1]))) {
        if (s.find('=') != std::string::npos) return store_setting(s);
        // "$N": grblHAL prints that one setting; GRBL wants its '='.
        if (grbl()) return error(GrblError::InvalidStatement);
        int n = std::atoi(s.c_str() + 1);
        if (!machine_.settings().has(n)) return error(53);
        for (const std::string& line : machine_.settings().report())
            if (line.starts_with(fmt::format("${}=", n))) emit(line);
    } else {
        // GRBL reads an unknown "$X..." as a setting number and fails on the letter.
        return error(grbl() ? GrblError::BadNumberFormat : GrblError::InvalidStatement);
    }
    emit("ok");
}

}  // namespace btf
