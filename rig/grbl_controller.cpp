#include "rig/grbl_controller.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>

#include "rig/motion.h"

namespace btf {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::string_view kAxisOrder = "XYZABC";

Clock::duration seconds_d(double s) {
    // Saturated (a NaN is 0): a limit computed from absurd settings must not overflow the
    // clock's integer ticks (undefined behaviour).
    s = std::isnan(s) ? 0.0 : std::clamp(s, 0.0, 1e7);
    return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}

ControllerState from_grbl(GrblState s) {
    switch (s) {
        case GrblState::Alarm:
            return ControllerState::Alarm;
        case GrblState::Run:
        case GrblState::Jog:
        case GrblState::Home:
            return ControllerState::Run;
        case GrblState::Hold:
        case GrblState::Door:
            return ControllerState::Hold;
        default:
            return ControllerState::Idle;
    }
}

}  // namespace

std::string_view controller_state_name(ControllerState s) {
    switch (s) {
        case ControllerState::Disconnected:
            return "Disconnected";
        case ControllerState::Init:
            return "Init";
        case ControllerState::Idle:
            return "Idle";
        case ControllerState::Alarm:
            return "Alarm";
        case ControllerState::Run:
            return "Run";
        case ControllerState::Hold:
            return "Hold";
    }
    return "?";
}

GrblController::GrblController(GrblControllerConfig config) : config_(std::move(config)) {
    for (const auto& a : config_.axes)
        if (kAxisOrder.find(a.letter) == std::string_view::npos)
            throw InputError(
                fmt::format("controller '{}'", config_.name),
                fmt::format("axis '{}' has letter '{}', not one of XYZABC", a.name, a.letter));
}

GrblController::~GrblController() = default;

const ControllerAxis& GrblController::axis(char letter) const {
    for (const auto& a : config_.axes)
        if (a.letter == letter) return a;
    throw Error(fmt::format("{}: no axis with letter {}", config_.name, letter));
}

void GrblController::require_link() const {
    if (!streamer_ || state_ == ControllerState::Disconnected)
        throw Error(fmt::format("{}: not connected", config_.name));
}

// Every operation runs through here so that link failures and alarms leave the state
// machine (and position trust) right before the error propagates.
template <class F>
auto GrblController::guarded(F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const GrblAlarmError& e) {
        state_ = ControllerState::Alarm;
        if (grbl_alarm_loses_position(e.code())) trusted_ = false;
        throw;
    } catch (const GrblLinkError& e) {
        trusted_ = false;
        if (e.kind() == GrblLinkError::Kind::Reset) {
            state_ = ControllerState::Init;
        } else {
            // After a hang-up or silence the link is out of step: reconnect to continue.
            state_ = ControllerState::Disconnected;
            if (transport_) transport_->close();
        }
        throw;
    }
}

void GrblController::connect() {
    disconnect();
    state_ = ControllerState::Init;
    trusted_ = false;
    open_link();
    guarded([&] {
        transport_->discard_input();
        wake_up();
        read_build_info();
        read_settings();
        update_from_status(query_status());
    });
    refuse_mismatched_settings();
    // GRBL with homing enabled boots locked in Alarm until $H: Idle after a connect means
    // the board was homed since it powered up (or an operator unlocked it with $X). grblHAL
    // boots Idle unless told otherwise, but says which axes are homed ($#'s [HOME:..:mask]).
    bool homed = homing_.enabled && state_ != ControllerState::Alarm && homing_covers_axes();
    if (homed && homing_.cycles_mask) homed = all_axes_homed();
    trusted_ = config_.trust_position || homed;
}

bool GrblController::all_axes_homed() {
    std::optional<unsigned> mask;
    guarded([&] {
        GrblReply r = streamer_->command("$#");
        for (const auto& line : r.body) {
            auto f = parse_feedback(line);
            if (!f || f->tag != "HOME") continue;
            auto colon = f->body.rfind(':');
            if (colon == std::string::npos) continue;
            mask = static_cast<unsigned>(std::strtoul(f->body.c_str() + colon + 1, nullptr, 10));
        }
    });
    if (!mask) return homing_covers_axes();  // a grblHAL without the homed mask
    for (const auto& a : config_.axes)
        if (!(*mask & (1u << grbl_axis_index(a.letter)))) return false;
    return true;
}

bool GrblController::answers_status_while_homing() const {
    auto is_hal = [](std::string s) {
        for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
        return s.find("grblhal") != std::string::npos;
    };
    if (!((banner_ && is_hal(banner_->firmware)) || is_hal(firmware_))) return false;
    // grblHAL's $10 bit 12, "Enable when homing" (4096).
    auto report = reported_number(settings_, 10);
    return report && *report >= 0 && *report < 1e9 && (static_cast<unsigned long>(*report) & 4096u);
}

bool GrblController::homing_covers_axes() const {
    if (!homing_.cycles_mask) return true;
    for (const auto& a : config_.axes)
        if (!(*homing_.cycles_mask & (1u << grbl_axis_index(a.letter)))) return false;
    return true;
}

void GrblController::open_link() {
    try {
        transport_ = open_transport(config_.address, config_.baud);
    } catch (const Error& e) {
        state_ = ControllerState::Disconnected;
        // The first time, a port that cannot be opened is the rig file's or the option's
        // address; later (a USB adapter re-enumerating after a drop) it may come back.
        if (ever_opened_ || e.kind() == ErrorKind::Input) throw;
        throw InputError(fmt::format("controller '{}'", config_.name),
                         fmt::format("{} (btf rig ports lists the serial ports; --controller "
                                     "{}=ADDRESS picks another)",
                                     e.what(), config_.name));
    }
    ever_opened_ = true;
    GrblStreamer::Options so;
    so.name = config_.name;
    so.mode = config_.mode;
    so.reply_timeout = config_.timing.reply_timeout;
    streamer_ = std::make_unique<GrblStreamer>(*transport_, so);
    last_alarm_ = 0;
    streamer_->set_listener([this](const GrblLine& l) {
        if (l.kind == GrblLineKind::Alarm) last_alarm_ = l.code;
        if (sink_) sink_(l);
    });
}

bool GrblController::pump_banner(std::chrono::milliseconds wait) {
    auto deadline = Clock::now() + wait;
    while (!streamer_->banner_seen()) {
        try {
            if (!streamer_->pump(deadline, [&] { return streamer_->banner_seen(); })) return false;
        } catch (const GrblAlarmError&) {
            // ALARM:3 (reset while moving) and the like precede the banner: keep reading.
        }
    }
    return true;
}

bool GrblController::answers_blank_line() {
    // A blank line answers "ok". A board still booting may print its banner instead (and
    // swallow the line): either proves it alive.
    streamer_->send_async("");
    auto answered = [&] { return streamer_->in_flight() == 0 || streamer_->banner_seen(); };
    streamer_->pump(Clock::now() + config_.timing.reply_timeout / 5, answered);
    bool alive = answered();
    if (streamer_->banner_seen() && streamer_->in_flight() > 0) {
        streamer_->pump(Clock::now() + std::chrono::milliseconds(200),
                        [&] { return streamer_->in_flight() == 0; });
        streamer_->drop_pending();
    }
    return alive;
}

// A board that resets when the port opens (Arduino) prints its banner; others (native USB,
// TCP) may not. Wait a little, then wake it with a blank line, then a reset.
void GrblController::wake_up() {
    streamer_->begin_reset();
    bool alive = pump_banner(config_.timing.banner_wait) || answers_blank_line();
    if (!alive) {
        streamer_->begin_reset();
        streamer_->realtime(0x18);
        alive = pump_banner(config_.timing.banner_wait);
    }
    if (!alive)
        throw GrblLinkError(fmt::format("{}: no GRBL controller answers at {} (no banner, no "
                                        "reply to a blank line or a soft reset)",
                                        config_.name, config_.address),
                            GrblLinkError::Kind::Timeout);
    streamer_->expect_banner(false);
    banner_ = streamer_->banner();
}

// Build info: firmware and the receive-buffer size for character counting.
void GrblController::read_build_info() {
    std::string firmware = "Grbl";
    try {
        GrblReply info = streamer_->command("$I");
        for (const auto& line : info.body) {
            auto f = parse_feedback(line);
            if (!f) continue;
            if (f->tag == "VER") version_ = f->body;
            if (f->tag == "FIRMWARE") firmware = f->body;
            if (f->tag == "OPT")
                if (auto o = parse_build_options(f->body); o && o->rx_buffer_bytes)
                    rx_buffer_bytes_ = *o->rx_buffer_bytes;
        }
    } catch (const GrblCommandError&) {
        // GRBL before 1.1 has no $I; the settings check still applies.
    }
    // Without a banner (flushed, or a board that does not reset on connect) name the
    // firmware from $I: "[VER:1.1f.20240101:...]" and grblHAL's "[FIRMWARE:grblHAL]".
    firmware_ = firmware;
    if (!banner_ && !version_.empty())
        banner_ = GrblBanner{firmware, version_.substr(0, version_.find('.', 2))};
    streamer_->set_rx_buffer_bytes(rx_buffer_bytes_);
}

void GrblController::read_settings() {
    GrblReply all = streamer_->command("$$");
    settings_.clear();
    for (const auto& line : all.body)
        if (auto s = parse_setting(line)) settings_[s->number] = s->value;
    update_mappings();
}

void GrblController::refuse_mismatched_settings() {
    auto mismatches = check_settings();
    if (mismatches.empty() || config_.ignore_settings_mismatch) return;
    std::string list;
    for (const auto& m : mismatches) list += (list.empty() ? "" : "; ") + m.describe();
    disconnect();
    throw Error(
        fmt::format("{} at {}: controller settings differ from the rig file: {} "
                    "(fix the controller with $N=value or the rig file, or pass "
                    "--ignore-settings)",
                    config_.name, config_.address, list));
}

void GrblController::disconnect() {
    streamer_.reset();
    if (transport_) transport_->close();
    transport_.reset();
    state_ = ControllerState::Disconnected;
    trusted_ = false;
}

std::vector<SettingMismatch> GrblController::check_settings() const {
    return compare_settings(config_.expected_settings, settings_, config_.settings_tolerance);
}

const MachineMapping& GrblController::mapping(const ControllerAxis& a) const {
    return mappings_.at(a.letter);
}

void GrblController::update_mappings() {
    HomingSetup h = homing_setup(settings_, config_.expected_settings);
    homing_ = h;
    mappings_.clear();
    for (const auto& a : config_.axes) mappings_[a.letter] = machine_mapping(a.spec(), h);
}

std::vector<double> GrblController::machine_position(const GrblStatus& s) const {
    if (!s.mpos.empty()) return s.mpos;
    std::vector<double> p = s.wpos;
    for (size_t i = 0; i < p.size() && i < wco_.size(); ++i) p[i] += wco_[i];
    return p;
}

void GrblController::update_from_status(const GrblStatus& s) {
    if (!s.wco.empty()) wco_ = s.wco;
    machine_ = machine_position(s);
    state_ = from_grbl(s.state);
}

GrblStatus GrblController::query_status() {
    require_link();
    return guarded([&] {
        // With $10=0 GRBL reports WPos and sends WCO only every 10-30 reports: ask until the
        // offset is known so that machine positions are exact.
        for (int attempt = 0; attempt < 40; ++attempt) {
            long before = streamer_->status_count();
            streamer_->realtime('?');
            if (!streamer_->pump(Clock::now() + config_.timing.reply_timeout,
                                 [&] { return streamer_->status_count() > before; }))
                throw GrblLinkError(
                    fmt::format("{}: no status report within {:.1f} s", config_.name,
                                config_.timing.reply_timeout.count() / 1000.0),
                    GrblLinkError::Kind::Timeout);
            GrblStatus s = *streamer_->last_status();
            if (!s.wco.empty()) wco_ = s.wco;
            if (!s.mpos.empty() || !wco_.empty()) {
                update_from_status(s);
                return s;
            }
        }
        throw Error(fmt::format("{}: the controller reports WPos but never its WCO", config_.name));
    });
}

std::map<char, double> GrblController::position() {
    query_status();
    std::map<char, double> out;
    for (const auto& a : config_.axes) {
        size_t i = kAxisOrder.find(a.letter);
        if (i >= machine_.size())
            throw Error(fmt::format("{}: the status report has {} axes, no {} (axis '{}')",
                                    config_.name, machine_.size(), a.letter, a.name));
        out[a.letter] = mapping(a).to_rig(machine_[i]);
    }
    return out;
}

void GrblController::home() {
    require_link();
    guarded([&] {
        streamer_->send_async("$H");
        // GRBL 1.1 answers no status request while a homing cycle runs, so silence is normal
        // there: its watchdog is the homing timeout itself. grblHAL answers them: a grblHAL
        // that falls silent is a dead link, found by the usual watchdog.
        auto limit = std::chrono::duration_cast<std::chrono::milliseconds>(
            seconds_d(config_.timing.homing_timeout_s));
        auto watchdog =
            answers_status_while_homing() ? std::min(config_.timing.watchdog, limit) : limit;
        auto aborted = [&] { return operator_.abort && operator_.abort(); };
        bool done = streamer_->pump_watched(
            Clock::now() + limit, [&] { return streamer_->in_flight() == 0 || aborted(); },
            config_.timing.poll, watchdog);
        if (streamer_->in_flight() > 0 && aborted()) stop_for_operator();
        if (!done)
            throw GrblLinkError(fmt::format("{}: homing did not finish within {:.0f} s",
                                            config_.name, config_.timing.homing_timeout_s),
                                GrblLinkError::Kind::Timeout);
        streamer_->wait_all(
            config_.timing.reply_timeout);  // throws on error:N (SettingDisabled: no homing)
    });
    query_status();
    if (!homing_covers_axes() || (homing_.cycles_mask && !all_axes_homed())) {
        std::string missing;
        for (const auto& a : config_.axes)
            if (!(*homing_.cycles_mask & (1u << grbl_axis_index(a.letter))))
                missing +=
                    fmt::format("{}'{}' ({})", missing.empty() ? "" : ", ", a.name, a.letter);
        trusted_ = false;
        if (missing.empty())
            throw Error(
                fmt::format("{}: after $H the controller reports its axes not homed "
                            "($#'s HOME mask); home again (btf rig home)",
                            config_.name));
        throw Error(
            fmt::format("{}: $H did not home axis {}: it is in no homing cycle "
                        "($44..$49); run btf rig configure",
                        config_.name, missing));
    }
    trusted_ = true;
}

void GrblController::unlock() {
    require_link();
    guarded([&] { streamer_->command("$X"); });
    query_status();
}

void GrblController::require_motion_allowed() const {
    require_link();
    if (state_ == ControllerState::Alarm)
        throw Error(fmt::format("{}: in Alarm state: home (or unlock) first", config_.name));
    if (!trusted_)
        throw Error(
            fmt::format("{}: positions are not trusted after a connect, reset or alarm: "
                        "home first (btf rig home), or pass --trust-position",
                        config_.name));
}

const std::string& GrblController::last_message() const {
    static const std::string none;
    return streamer_ ? streamer_->last_message() : none;
}

void GrblController::jog(char letter, double target_deg, double feed_deg_per_min) {
    require_motion_allowed();
    const ControllerAxis& a = axis(letter);
    if (!(target_deg >= a.min_deg - 1e-9 && target_deg <= a.max_deg + 1e-9))
        throw InputError(
            fmt::format("axis '{}'", a.name),
            fmt::format("jog target {:.3f} deg is outside the rig's range [{:g}, {:g}]", target_deg,
                        a.min_deg, a.max_deg));
    if (!(feed_deg_per_min > 0))
        throw InputError("jog feed", fmt::format("{} deg/min is not > 0", feed_deg_per_min));
    double machine = std::round(mapping(a).to_machine(target_deg) * 1000) / 1000;
    if (machine == 0) machine = 0;
    double feed = std::min(feed_deg_per_min, a.max_rate_deg_per_min);
    std::string line = fmt::format("$J=G90 G53 {}{:.3f} F{:.0f}", letter, machine, feed);
    double from = machine_.size() > size_t(grbl_axis_index(letter))
                      ? machine_[size_t(grbl_axis_index(letter))]
                      : machine;
    double expected =
        std::abs(machine - from) / (feed / 60.0) + feed / 60.0 / std::max(a.accel_deg_per_s2, 1e-9);
    guarded([&] {
        streamer_->command(line);
        state_ = ControllerState::Run;
        double limit =
            expected * config_.timing.motion_timeout_factor + config_.timing.motion_timeout_extra_s;
        // A jog is done when a status asked for after its ok says Idle again.
        long asked = streamer_->status_count();
        auto idle = [&] {
            auto st = streamer_->last_status();
            return streamer_->status_count() > asked && st && st->state == GrblState::Idle;
        };
        auto aborted = [&] { return operator_.abort && operator_.abort(); };
        if (!streamer_->pump_watched(
                Clock::now() + seconds_d(limit), [&] { return idle() || aborted(); },
                config_.timing.poll, config_.timing.watchdog)) {
            streamer_->realtime(char(0x85));  // jog cancel: decelerates, empties the jog queue
            throw GrblLinkError(fmt::format("{}: the jog did not end within {:.1f} s; jog "
                                            "cancel sent",
                                            config_.name, limit),
                                GrblLinkError::Kind::Timeout);
        }
        if (!idle() && aborted()) cancel_jog_for_operator();
    });
    query_status();
}

GrblReply GrblController::send_line(const std::string& line) {
    require_link();
    return guarded([&] { return streamer_->command(line); });
}

void GrblController::send_realtime(char c) {
    require_link();
    guarded([&] {
        if (c == 0x18) streamer_->begin_reset();
        streamer_->realtime(c);
    });
    if (c == 0x18) forget_motion();
}

void GrblController::listen(std::chrono::milliseconds wait,
                            const std::function<void(const GrblLine&)>& sink) {
    require_link();
    sink_ = sink;
    try {
        guarded([&] {
            try {
                streamer_->pump(Clock::now() + wait, [] { return false; });
            } catch (const GrblAlarmError&) {
                // Shown to the sink already; the console goes on.
            }
            if (streamer_->banner_seen()) {
                streamer_->expect_banner(false);
                streamer_->forget_banner();
            }
        });
    } catch (...) {
        sink_ = nullptr;
        throw;
    }
    sink_ = nullptr;
}

void GrblController::write_settings(const std::vector<std::string>& lines) {
    require_link();
    guarded([&] {
        for (const std::string& l : lines) streamer_->command(l);
    });
    guarded([&] { read_settings(); });
}

void GrblController::start_move(const std::map<char, double>& targets_deg) {
    require_motion_allowed();
    std::string line = "G90 G53 G0";
    std::map<char, double> machine_targets;
    for (auto [letter, deg] : targets_deg) {
        const ControllerAxis& a = axis(letter);
        if (!(deg >= a.min_deg - 1e-9 && deg <= a.max_deg + 1e-9))
            throw InputError(
                fmt::format("axis '{}'", a.name),
                fmt::format("target {:.3f} deg is outside the rig's range [{:g}, {:g}]", deg,
                            a.min_deg, a.max_deg));
        double machine = std::round(mapping(a).to_machine(deg) * 1000) / 1000;
        if (machine == 0) machine = 0;  // no "-0.000"
        line += fmt::format(" {}{:.3f}", letter, machine);
        machine_targets[letter] = machine;
    }
    double t = own_move_time(machine_targets);
    guarded([&] { streamer_->enqueue(line); });
    for (auto [letter, m] : machine_targets) targets_[letter] = m;
    expected_s_ += t;
    state_ = ControllerState::Run;
}

double GrblController::own_move_time(const std::map<char, double>& machine_targets) const {
    std::vector<double> delta;
    std::vector<AxisDynamics> dyn;
    for (auto [letter, m] : machine_targets) {
        const ControllerAxis& a = axis(letter);
        int i = grbl_axis_index(letter);
        auto from = targets_.count(letter)        ? targets_.at(letter)
                    : size_t(i) < machine_.size() ? machine_[size_t(i)]
                                                  : m;
        auto setting = [&](int n, double fallback) {
            auto v = reported_number(settings_, n + i);
            return v && *v > 0 ? *v : fallback;
        };
        delta.push_back(m - from);
        dyn.push_back(
            {setting(110, a.max_rate_deg_per_min) / 60.0, setting(120, a.accel_deg_per_s2)});
    }
    return coordinated_move_time(delta, dyn);
}

void GrblController::wait_motion(double expected_s) {
    require_link();
    guarded([&] {
        streamer_->send_async("G4 P0");  // its ok comes only when all motion has finished
        double limit = std::max(expected_s, expected_s_) * config_.timing.motion_timeout_factor +
                       config_.timing.motion_timeout_extra_s;
        auto deadline = Clock::now() + seconds_d(limit);
        auto finished = [&] { return streamer_->in_flight() == 0; };
        auto held = [&] {
            auto st = streamer_->last_status();
            return st && (st->state == GrblState::Hold || st->state == GrblState::Door) &&
                   !hold_requested_;
        };
        auto aborted = [&] { return operator_.abort && operator_.abort(); };
        for (;;) {
            // One watched wait (its watchdog spans it all) that also ends for the operator.
            if (streamer_->pump_watched(
                    deadline, [&] { return finished() || held() || aborted(); },
                    config_.timing.poll, config_.timing.watchdog) &&
                finished())
                break;
            if (aborted()) stop_for_operator();
            auto st = streamer_->last_status();
            if (held()) {
                auto held_since = Clock::now();
                wait_out_hold(*st);
                deadline += Clock::now() - held_since;  // a pause is not a stuck axis
                continue;
            }
            std::string state = st ? std::string(grbl_state_name(st->state)) : "unknown";
            std::string stopped = halt();
            throw GrblLinkError(
                fmt::format("{}: motion did not finish within {:.1f} s (expected {:.1f} s on "
                            "the board's own rates; controller state {}): {}",
                            config_.name, limit, std::max(expected_s, expected_s_), state, stopped),
                GrblLinkError::Kind::Timeout);
        }
        streamer_->wait_all(config_.timing.reply_timeout);
    });
    // G4 P0 answered: motion is done; confirm with an Idle status and check where we are.
    auto deadline = Clock::now() + config_.timing.reply_timeout;
    GrblStatus s = query_status();
    while (s.state == GrblState::Run && Clock::now() < deadline) s = query_status();
    if (s.state != GrblState::Idle)
        throw Error(fmt::format("{}: after the motion the controller is {}, not Idle", config_.name,
                                grbl_state_name(s.state)));
    for (auto [letter, target] : targets_) {
        const ControllerAxis& a = axis(letter);
        size_t i = kAxisOrder.find(letter);
        if (i >= machine_.size()) continue;
        double tol = std::max(config_.position_tolerance_deg,
                              a.steps_per_deg > 0 ? 1.0 / a.steps_per_deg : 0.0) +
                     1e-3;
        if (std::abs(machine_[i] - target) > tol) {
            trusted_ = false;
            throw Error(
                fmt::format("{}: axis '{}' ({}) stopped at {:.3f} deg, commanded {:.3f} "
                            "deg: steps lost or the axis stalled; re-home before "
                            "continuing",
                            config_.name, a.name, letter, mapping(a).to_rig(machine_[i]),
                            mapping(a).to_rig(target)));
        }
    }
    targets_.clear();
    expected_s_ = 0;
}

void GrblController::feed_hold() {
    require_link();
    hold_requested_ = true;
    guarded([&] { streamer_->realtime('!'); });
    query_status();
}

void GrblController::resume() {
    require_link();
    guarded([&] { streamer_->realtime('~'); });
    hold_requested_ = false;
    query_status();
}

void GrblController::wait_out_hold(const GrblStatus& held) {
    auto say = [&](const std::string& m) {
        if (operator_.say) operator_.say(m);
    };
    say(
        fmt::format("{}: the machine is in {} (a feed hold or door from the machine, not from "
                    "btf): press cycle start on the machine{} to continue, Ctrl-C twice to stop",
                    config_.name, held.state == GrblState::Door ? "Door" : "Hold",
                    operator_.resume ? ", or Enter here," : ""));
    auto held_now = [&] {
        auto st = streamer_->last_status();
        return st && (st->state == GrblState::Hold || st->state == GrblState::Door);
    };
    bool cycle_start_sent = false;
    while (held_now()) {
        if (operator_.abort && operator_.abort()) stop_for_operator();
        if (!cycle_start_sent && operator_.resume && operator_.resume()) {
            streamer_->realtime('~');
            cycle_start_sent = true;
            say(fmt::format("{}: cycle start sent", config_.name));
        }
        // The G4 P0 stays in flight throughout: wait on the status alone. The watchdog still
        // applies: a held machine answers status requests.
        streamer_->pump_watched(
            Clock::now() + 4 * config_.timing.poll, [&] { return !held_now(); },
            config_.timing.poll, config_.timing.watchdog);
        if (cycle_start_sent && held_now()) cycle_start_sent = false;  // e.g. the door is open
    }
    say(fmt::format("{}: running again; the capture continues", config_.name));
}

void GrblController::cancel_jog_for_operator() {
    // A jog is stopped by jog cancel: the board decelerates to rest and drops the jog, and
    // keeps its position (no reset). Only if it does not come to rest is it halted.
    streamer_->realtime(char(0x85));
    long asked = streamer_->status_count();
    bool at_rest = streamer_->pump_watched(
        Clock::now() + config_.timing.reply_timeout,
        [&] {
            auto st = streamer_->last_status();
            return streamer_->status_count() > asked && st && st->state == GrblState::Idle;
        },
        config_.timing.poll, config_.timing.watchdog);
    if (!at_rest) stop_for_operator();
    query_status();
    throw Error(
        fmt::format("{}: stopped by the operator: jog cancelled (0x85); the axis came "
                    "to rest and its position is still trusted",
                    config_.name));
}

void GrblController::stop_for_operator() {
    std::string stopped = halt();
    throw Error(fmt::format("{}: stopped by the operator: {}", config_.name, stopped));
}

std::string GrblController::halt() noexcept {
    try {
        if (!streamer_ || state_ == ControllerState::Disconnected)
            return "not connected: nothing sent (check the machine)";
        streamer_->realtime('!');
        // Wait for the deceleration to end (Hold:0) so the reset costs no steps.
        auto deadline = Clock::now() + config_.timing.reply_timeout;
        bool at_rest = false;
        while (!at_rest && Clock::now() < deadline) {
            long before = streamer_->status_count();
            streamer_->realtime('?');
            try {
                streamer_->pump(Clock::now() + config_.timing.poll,
                                [&] { return streamer_->status_count() > before; });
            } catch (const GrblAlarmError&) {
                break;  // it stopped by itself, in Alarm
            }
            auto st = streamer_->last_status();
            at_rest = st && ((st->state == GrblState::Hold && st->substate == 0) ||
                             st->state == GrblState::Idle || st->state == GrblState::Alarm);
            // A homing cycle ignores feed hold; the reset is how it is cut off (ALARM:6).
            if (st && st->state == GrblState::Home) break;
        }
        bool banner = reset_and_await_banner();
        streamer_->expect_banner(false);
        hold_requested_ = false;
        forget_motion();
        std::string where;
        try {
            auto p = position();
            for (const auto& a : config_.axes)
                where += fmt::format("{}{} {:.3f}", where.empty() ? "" : ", ", a.name, p[a.letter]);
        } catch (const std::exception&) {
            where = "position unknown";
        }
        return fmt::format(
            "feed hold{} and soft reset{} sent; stopped at {} (home before "
            "moving again)",
            at_rest ? "" : " (no confirmed stop)", banner ? "" : " (no banner after it)", where);
    } catch (const std::exception& e) {
        return fmt::format("stopping failed ({}): check that the machine has stopped", e.what());
    }
}

void GrblController::soft_reset() {
    require_link();
    guarded([&] {
        if (!reset_and_await_banner())
            throw GrblLinkError(
                fmt::format("{}: no banner within {:.1f} s after a soft reset", config_.name,
                            config_.timing.reply_timeout.count() / 1000.0),
                GrblLinkError::Kind::Timeout);
    });
    forget_motion();
    query_status();
}

bool GrblController::reset_and_await_banner() {
    streamer_->begin_reset();
    streamer_->realtime(0x18);
    if (!pump_banner(config_.timing.reply_timeout)) return false;
    streamer_->expect_banner(false);
    return true;
}

void GrblController::forget_motion() {
    trusted_ = false;
    targets_.clear();
    expected_s_ = 0;
}

void GrblController::trigger() {
    if (config_.trigger == TriggerKind::None) return;
    require_link();
    std::string dwell = fmt::format("G4 P{:.3f}", config_.trigger_pulse_s);
    auto timeout =
        config_.timing.reply_timeout +
        std::chrono::duration_cast<std::chrono::milliseconds>(seconds_d(config_.trigger_pulse_s));
    guarded([&] {
        // M8/M9 and G4 wait for motion to finish: the pulse starts only at rest.
        if (config_.trigger == TriggerKind::Coolant) {
            streamer_->command("M8");
            streamer_->command(dwell, timeout);
            streamer_->command("M9");
        } else {
            streamer_->command("G4 P0", timeout);
            streamer_->command(fmt::format("M64 P{}", config_.trigger_pin));
            streamer_->command(dwell, timeout);
            streamer_->command(fmt::format("M65 P{}", config_.trigger_pin));
        }
    });
}

}  // namespace btf
