#include "rig/grbl_controller.h"

#include <fmt/format.h>

#include <cmath>

namespace btf {

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::string_view kAxisOrder = "XYZABC";

Clock::duration seconds_d(double s) {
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

std::string SettingMismatch::describe() const {
    if (!controller)
        return fmt::format("${} ({} of axis '{}' {}) not reported by the controller", setting, what,
                           axis, letter);
    return fmt::format("${}={:g} but the rig has {} {:g} for axis '{}' ({})", setting, *controller,
                       what, rig, axis, letter);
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
    trusted_ = config_.trust_position;
}

void GrblController::open_link() {
    try {
        transport_ = open_transport(config_.address, config_.baud);
    } catch (...) {
        state_ = ControllerState::Disconnected;
        throw;
    }
    GrblStreamer::Options so;
    so.name = config_.name;
    so.mode = config_.mode;
    so.reply_timeout = config_.timing.reply_timeout;
    streamer_ = std::make_unique<GrblStreamer>(*transport_, so);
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
    if (!banner_ && !version_.empty())
        banner_ = GrblBanner{firmware, version_.substr(0, version_.find('.', 2))};
    streamer_->set_rx_buffer_bytes(rx_buffer_bytes_);
}

void GrblController::read_settings() {
    GrblReply all = streamer_->command("$$");
    settings_.clear();
    for (const auto& line : all.body)
        if (auto s = parse_setting(line)) settings_[s->number] = s->value;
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
    std::vector<SettingMismatch> out;
    for (const auto& a : config_.axes) {
        int index = static_cast<int>(kAxisOrder.find(a.letter));
        struct Check {
            int base;
            const char* what;
            double rig;
        };
        for (const Check& c : {Check{100, "steps per degree", a.steps_per_deg},
                               Check{110, "max rate (deg/min)", a.max_rate_deg_per_min},
                               Check{120, "acceleration (deg/s^2)", a.accel_deg_per_s2},
                               Check{130, "max travel (deg)", a.max_deg - a.min_deg}}) {
            SettingMismatch m{a.name, a.letter, c.base + index, c.what, c.rig, std::nullopt};
            auto it = settings_.find(m.setting);
            if (it != settings_.end()) {
                auto v = GrblSetting{m.setting, it->second}.number_value();
                if (v && std::abs(*v - c.rig) <= config_.settings_tolerance * std::abs(c.rig))
                    continue;
                m.controller = v ? *v : std::nan("");
            }
            out.push_back(m);
        }
    }
    return out;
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
        out[a.letter] = machine_[i] + a.home_deg;
    }
    return out;
}

void GrblController::home() {
    require_link();
    guarded([&] {
        streamer_->send_async("$H");
        // GRBL 1.1 answers no status request while a homing cycle runs (grblHAL does), so
        // silence is normal here: the watchdog is the homing timeout itself.
        auto limit = std::chrono::duration_cast<std::chrono::milliseconds>(
            seconds_d(config_.timing.homing_timeout_s));
        bool done = streamer_->pump_watched(
            Clock::now() + limit, [&] { return streamer_->in_flight() == 0; }, config_.timing.poll,
            limit);
        if (!done)
            throw GrblLinkError(fmt::format("{}: homing did not finish within {:.0f} s",
                                            config_.name, config_.timing.homing_timeout_s),
                                GrblLinkError::Kind::Timeout);
        streamer_->wait_all(
            config_.timing.reply_timeout);  // throws on error:N (SettingDisabled: no homing)
    });
    query_status();
    trusted_ = true;
}

void GrblController::unlock() {
    require_link();
    guarded([&] { streamer_->command("$X"); });
    query_status();
}

void GrblController::start_move(const std::map<char, double>& targets_deg) {
    require_link();
    if (state_ == ControllerState::Alarm)
        throw Error(fmt::format("{}: in Alarm state: home (or unlock) first", config_.name));
    if (!trusted_)
        throw Error(
            fmt::format("{}: positions are not trusted after a connect, reset or alarm: "
                        "home first (btf rig home), or pass --trust-position",
                        config_.name));
    std::string line = "G90 G53 G0";
    for (auto [letter, deg] : targets_deg) {
        const ControllerAxis& a = axis(letter);
        if (!(deg >= a.min_deg - 1e-9 && deg <= a.max_deg + 1e-9))
            throw InputError(
                fmt::format("axis '{}'", a.name),
                fmt::format("target {:.3f} deg is outside the rig's range [{:g}, {:g}]", deg,
                            a.min_deg, a.max_deg));
        double machine = deg - a.home_deg;
        if (std::abs(machine) < 5e-4) machine = 0;  // no "-0.000"
        line += fmt::format(" {}{:.3f}", letter, machine);
        targets_[letter] = std::round(machine * 1000) / 1000;
    }
    guarded([&] { streamer_->enqueue(line); });
    state_ = ControllerState::Run;
}

void GrblController::wait_motion(double expected_s) {
    require_link();
    guarded([&] {
        streamer_->send_async("G4 P0");  // its ok comes only when all motion has finished
        double limit = expected_s * config_.timing.motion_timeout_factor +
                       config_.timing.motion_timeout_extra_s;
        bool done = streamer_->pump_watched(
            Clock::now() + seconds_d(limit), [&] { return streamer_->in_flight() == 0; },
            config_.timing.poll, config_.timing.watchdog);
        if (!done) {
            auto st = streamer_->last_status();
            throw GrblLinkError(
                fmt::format("{}: motion did not finish within {:.1f} s (controller state {})",
                            config_.name, limit,
                            st ? std::string(grbl_state_name(st->state)) : "unknown"),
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
            throw Error(fmt::format(
                "{}: axis '{}' ({}) stopped at {:.3f} deg, commanded {:.3f} "
                "deg: steps lost or the axis stalled; re-home before "
                "continuing",
                config_.name, a.name, letter, machine_[i] + a.home_deg, target + a.home_deg));
        }
    }
    targets_.clear();
}

void GrblController::feed_hold() {
    require_link();
    guarded([&] { streamer_->realtime('!'); });
    query_status();
}

void GrblController::resume() {
    require_link();
    guarded([&] { streamer_->realtime('~'); });
    query_status();
}

void GrblController::soft_reset() {
    require_link();
    guarded([&] {
        streamer_->begin_reset();
        streamer_->realtime(0x18);
        if (!pump_banner(config_.timing.reply_timeout))
            throw GrblLinkError(
                fmt::format("{}: no banner within {:.1f} s after a soft reset", config_.name,
                            config_.timing.reply_timeout.count() / 1000.0),
                GrblLinkError::Kind::Timeout);
        streamer_->expect_banner(false);
    });
    trusted_ = false;
    targets_.clear();
    query_status();
}

void GrblController::trigger() {
    if (config_.trigger == TriggerKind::None) return;
    require_link();
    std::string dwell = fmt::format("G4 P{:.3f}", config_.trigger_pulse_s);
    auto timeout = config_.timing.reply_timeout +
                   std::chrono::milliseconds(static_cast<long>(config_.trigger_pulse_s * 1000));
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
