#include "rig/grbl_sim_machine.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/error.h"

namespace btf {

namespace {

constexpr std::string_view kAxisOrder = "XYZABC";
/// GRBL's HOMING_AXIS_SEARCH_SCALAR: the seek looks this many times the travel for a switch.
constexpr double kSearchScale = 1.5;
/// A target this close outside the travel is inside: the firmware compares floats that the
/// host printed with three decimals.
constexpr double kLimitSlack = 1e-6;

SimClock::duration seconds_d(double s) {
    return std::chrono::duration_cast<SimClock::duration>(std::chrono::duration<double>(s));
}

/// Every letter of GRBL's order up to the highest one used (boards have at least X, Y, Z).
std::string board_letters(const std::vector<SimulatedAxis>& axes) {
    size_t highest = 2;
    for (const auto& a : axes) {
        auto i = kAxisOrder.find(a.letter);
        if (i == std::string_view::npos)
            throw InputError("axes",
                             fmt::format("'{}' is not a GRBL axis letter (XYZABC)", a.letter));
        highest = std::max(highest, i);
    }
    return std::string(kAxisOrder.substr(0, highest + 1));
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Segments and outputs

double SimSegment::distance_at(double t) const {
    if (!decel()) return profile.distance_at(std::min(t, profile.duration()));
    t = std::clamp(t, 0.0, duration());
    return v0 * t - 0.5 * a * t * t;
}

double SimSegment::speed_at(double t) const {
    if (decel()) return std::max(0.0, v0 - a * t);
    const auto& p = profile;
    if (t <= 0 || t >= p.duration()) return 0;
    if (t < p.t_accel) return p.accel * t;
    if (t < p.t_accel + p.t_cruise) return p.peak_rate;
    return p.accel * (p.duration() - t);
}

std::vector<double> SimSegment::position_at(double t) const {
    double s = distance_at(t);
    std::vector<double> p = start;
    for (size_t i = 0; i < p.size(); ++i) p[i] += dir[i] * s;
    return p;
}

void SimOutputs::record(const std::string& output, bool on) {
    double t = std::chrono::duration<double>(SimClock::now() - t_start_).count();
    events_.push_back({t, output, on});
    changed_ = true;
}

void SimOutputs::coolant(int m) {
    if (m == 8 && !flood_) record("flood", flood_ = true);
    if (m == 7 && !mist_) record("mist", mist_ = true);
    if (m == 9) {
        if (flood_) record("flood", flood_ = false);
        if (mist_) record("mist", mist_ = false);
    }
}

void SimOutputs::spindle(int m, double rpm) {
    rpm_ = rpm;
    if (m == spindle_) return;
    bool was_on = spindle_ != 5;
    spindle_ = m;
    if (was_on != (m != 5)) record("spindle", m != 5);
    changed_ = true;
}

void SimOutputs::aux(int pin, bool on) {
    if (on == (aux_on_.count(pin) > 0)) return;
    if (on)
        aux_on_.insert(pin);
    else
        aux_on_.erase(pin);
    record(fmt::format("aux{}", pin), on);
}

void SimOutputs::all_off() {
    coolant(9);
    spindle(5, 0);
    for (int p : aux_on_) record(fmt::format("aux{}", p), false);
    aux_on_.clear();
}

std::string SimOutputs::accessories() const {
    std::string s = spindle_ == 3 ? "S" : spindle_ == 4 ? "C" : "";
    return s + (flood_ ? "F" : "") + (mist_ ? "M" : "");
}

// ---------------------------------------------------------------------------------------------
// Axes and settings

SimMachine::SimMachine(const GrblSimulatorOptions& o)
    : flavor_(o.flavor),
      letters_(board_letters(o.axes)),
      time_scale_(o.time_scale),
      planner_blocks_(o.planner_blocks > 0             ? o.planner_blocks
                      : o.flavor == GrblFlavor::Grbl11 ? 15
                                                       : 100),
      settings_(o.flavor, letters_.size()),
      outputs_(SimClock::now()) {
    init_settings(o);
    pos_.assign(axis_count(), 0.0);
    planned_ = pos_;
    wco_ = o.work_offset;
    wco_.resize(axis_count(), 0.0);
    state_ = homing_init_lock() ? GrblState::Alarm : GrblState::Idle;
}

void SimMachine::init_settings(const GrblSimulatorOptions& o) {
    bool grbl = flavor_ == GrblFlavor::Grbl11;
    // GRBL 1.1h locks at power-up whenever homing is on (HOMING_INIT_LOCK); grblHAL needs
    // $22 bit 2 for that, and bit 6 lets $X override the lock as GRBL's does.
    settings_.configure(22, o.homing_enabled ? (grbl ? 1 : 1 + 4 + 64) : 0);
    settings_.configure(25, o.homing_seek_deg_per_min);
    settings_.configure(27, o.homing_pulloff_deg);
    if (o.report_wpos) settings_.configure(10, bits(10) & ~1u);
    if (!grbl) {
        if (o.homing_cycles.size() > static_cast<size_t>(settings_.homing_cycle_count()))
            throw InputError(
                "homing cycles",
                fmt::format("{} given, the board has {} ($44..${})", o.homing_cycles.size(),
                            settings_.homing_cycle_count(), 43 + settings_.homing_cycle_count()));
        unsigned all = (1u << axis_count()) - 1;
        for (size_t c = 0; c < o.homing_cycles.size(); ++c)
            settings_.configure(44 + static_cast<int>(c), o.homing_cycles[c] & all);
    }
    SimulatedAxis fallback;  // a letter below the highest one used, not configured
    phys_off_.assign(axis_count(), fallback.start_offset_deg);
    for (size_t i = 0; i < axis_count(); ++i) {
        const SimulatedAxis* a = &fallback;
        for (const auto& c : o.axes)
            if (c.letter == letters_[i]) a = &c;
        int k = static_cast<int>(i);
        settings_.configure(100 + k, a->steps_per_deg);
        settings_.configure(110 + k, a->max_rate_deg_per_min);
        settings_.configure(120 + k, a->accel_deg_per_s2);
        settings_.configure(130 + k, a->travel_deg);
        phys_off_[i] = a->start_offset_deg;
    }
    for (auto [n, v] : o.settings) settings_.configure(n, v);
    // The firmware never holds soft limits without homing ($22=0 turns $20 off).
    if (!homing_enabled()) settings_.configure(20, 0);
    // The switch is at physical 0; at power-up the axis sits start_offset inside its travel.
    switch_at_min_.assign(axis_count(), false);
    for (size_t i = 0; i < axis_count(); ++i) {
        switch_at_min_[i] = homes_toward_min(i);
        if (!homes_toward_min(i)) phys_off_[i] = -phys_off_[i];
    }
}

unsigned SimMachine::bits(int number) const {
    double v = settings_.has(number) ? setting(number) : 0;
    return v >= 0 ? static_cast<unsigned>(std::lround(v)) : 0u;
}

bool SimMachine::homing_init_lock() const {
    if (!homing_enabled()) return false;
    if (flavor_ == GrblFlavor::Grbl11) return true;
    return (bits(22) & 4u) && homing_mask() != 0 && (homed_ & homing_mask()) != homing_mask();
}

bool SimMachine::homes_toward_min(size_t i) const {
    return (bits(23) >> i) & 1u;
}

std::vector<unsigned> SimMachine::homing_cycles() const {
    std::vector<unsigned> cycles;
    if (flavor_ == GrblFlavor::Grbl11) {
        // config.h's HOMING_CYCLE_0 (Z) and HOMING_CYCLE_1 (X and Y); further axes after.
        unsigned all = (1u << axis_count()) - 1;
        cycles = {4u, 3u, all & ~7u};
    } else {
        for (int c = 0; c < settings_.homing_cycle_count(); ++c) cycles.push_back(bits(44 + c));
    }
    std::erase(cycles, 0u);
    return cycles;
}

std::vector<double> SimMachine::home_position() const {
    std::vector<double> h(axis_count(), 0.0);
    bool origin_at_switch = flavor_ == GrblFlavor::GrblHal && (bits(22) & 8u);
    for (size_t i = 0; i < axis_count(); ++i)
        if ((homed_ & (1u << i)) && !origin_at_switch)
            h[i] = homes_toward_min(i) ? -setting(130 + static_cast<int>(i)) + setting(27)
                                       : -setting(27);
    return h;
}

unsigned SimMachine::homing_mask() const {
    unsigned m = 0;
    for (unsigned c : homing_cycles()) m |= c;
    return m;
}

AxisDynamics SimMachine::dynamics(size_t i) const {
    int k = static_cast<int>(i);
    return {setting(110 + k) / 60.0, setting(120 + k)};
}

bool SimMachine::unlock() {
    if (state_ != GrblState::Alarm) return false;
    state_ = GrblState::Idle;
    return true;
}

void SimMachine::power_up(SimClock::time_point now) {
    // Whatever was moving stops where it is; the board wakes up believing it is at 0.
    pos_ = position(now);
    for (size_t i = 0; i < axis_count(); ++i) phys_off_[i] += pos_[i];
    pos_.assign(axis_count(), 0.0);
    planned_ = pos_;
    seg_.reset();
    queue_.clear();
    outputs_.all_off();
    homed_ = 0;
    sub_ = 0;
    state_ = homing_init_lock() ? GrblState::Alarm : GrblState::Idle;
    if (state_ == GrblState::Idle && door_ajar_) {
        state_ = GrblState::Door;
        sub_ = 1;
    }
}

// ---------------------------------------------------------------------------------------------
// Limits

bool SimMachine::envelope(size_t i, double& lo, double& hi) const {
    double travel = setting(130 + static_cast<int>(i));
    lo = -travel;
    hi = 0;
    if (flavor_ == GrblFlavor::Grbl11) return true;
    // grblHAL checks only homed axes, against the work envelope homing set
    // (machine_limits.c): with hard limits the pull-off zone is outside it.
    if (!(homed_ & (1u << i))) return false;
    bool hard = bits(21) & 1u;
    double p = hard && (homing_mask() & (1u << i)) ? setting(27) : 0;
    if (bits(22) & 8u) {  // "set machine origin to 0"
        lo = homes_toward_min(i) ? 0 : -travel + p;
        hi = homes_toward_min(i) ? travel - p : 0;
    } else {
        lo = -travel + p;
        hi = -p;
    }
    return true;
}

bool SimMachine::outside_travel(const std::vector<double>& target) const {
    for (size_t i = 0; i < axis_count(); ++i) {
        double lo, hi;
        if (envelope(i, lo, hi) && (target[i] > hi + kLimitSlack || target[i] < lo - kLimitSlack))
            return true;
    }
    return false;
}

std::vector<double> SimMachine::clamp_to_travel(std::vector<double> target) const {
    for (size_t i = 0; i < axis_count(); ++i) {
        double lo, hi;
        if (envelope(i, lo, hi)) target[i] = std::clamp(target[i], lo, hi);
    }
    return target;
}

// ---------------------------------------------------------------------------------------------
// Motion

int SimMachine::free_blocks() const {
    return planner_blocks_ - static_cast<int>(queue_.size()) - (seg_ ? 1 : 0);
}

void SimMachine::queue_move(SimBlock block) {
    planned_ = block.target;
    queue_.push_back(std::move(block));
}

void SimMachine::queue_homing(int alarm_code, SimClock::time_point now, unsigned axes) {
    std::vector<unsigned> cycles = axes ? std::vector<unsigned>{axes} : homing_cycles();
    homed_ &= axes ? ~axes : ~homing_mask();
    state_ = GrblState::Home;
    sub_ = 0;
    for (size_t c = 0; c < cycles.size(); ++c) {
        SimBlock b;
        b.homing_axes = cycles[c];
        b.homing_last = c + 1 == cycles.size();
        b.queued = now;
        if (b.homing_last) b.alarm_code = alarm_code;
        queue_.push_back(std::move(b));
    }
}

SimClock::time_point SimMachine::real_time(const SimSegment& s, double rig_t) const {
    return s.t0 + seconds_d(rig_t / time_scale_);
}

double SimMachine::rig_elapsed(const SimSegment& s, SimClock::time_point now) const {
    return std::chrono::duration<double>(now - s.t0).count() * time_scale_;
}

std::vector<double> SimMachine::position(SimClock::time_point now) const {
    return seg_ ? seg_->position_at(rig_elapsed(*seg_, now)) : pos_;
}

double SimMachine::speed(SimClock::time_point now) const {
    return seg_ ? seg_->speed_at(rig_elapsed(*seg_, now)) * 60.0 : 0;
}

std::optional<SimClock::time_point> SimMachine::next_event() const {
    if (!seg_) return std::nullopt;
    auto next = real_time(*seg_, seg_->duration());
    if (seg_->alarm_at >= 0) next = std::min(next, real_time(*seg_, seg_->alarm_at));
    return next;
}

// One homing cycle seeks its axes together to their switches (at physical 0) at $25 and
// stops them a pull-off inside the travel; the locate passes and the debounce waits are
// the time the segment then stands still. A switch not within reach of the
// search (1.5 x travel) is GRBL's alarm 9, raised where the search gave up.
void SimMachine::plan_homing(SimBlock& b, std::vector<double>& delta,
                             std::vector<AxisDynamics>& dyn) {
    double pulloff = setting(27), seek = setting(25) / 60.0;
    bool found = true;
    for (size_t i = 0; i < axis_count(); ++i) {
        dyn[i].max_rate = seek;
        if (!(b.homing_axes & (1u << i))) continue;
        double phys = pos_[i] + phys_off_[i], reach = kSearchScale * setting(130 + int(i));
        double end = homes_toward_min(i) ? pulloff : -pulloff;
        if (std::abs(phys) > reach || homes_toward_min(i) != switch_at_min_[i]) {
            // No switch within reach ahead: the seek gives up after its search distance.
            found = false;
            end = phys + (homes_toward_min(i) ? -reach : reach);
        }
        delta[i] = end - phys;
    }
    if (!found) b.alarm_code = wire_code(GrblAlarm::HomingFailApproach);
}

void SimMachine::start_segment(SimBlock b, SimClock::time_point t0) {
    SimSegment s;
    s.start = pos_;
    s.t0 = t0;
    std::vector<double> delta(axis_count());
    std::vector<AxisDynamics> dyn(axis_count());
    for (size_t i = 0; i < axis_count(); ++i) dyn[i] = dynamics(i);
    if (b.homing())
        plan_homing(b, delta, dyn);
    else
        for (size_t i = 0; i < axis_count(); ++i) delta[i] = b.target[i] - pos_[i];
    PathLimits lim = coordinated_limits(delta, dyn);
    s.dir.assign(axis_count(), 0.0);
    if (lim.length > 0) {
        for (size_t i = 0; i < axis_count(); ++i) s.dir[i] = delta[i] / lim.length;
        double rate =
            b.rapid || b.homing() ? lim.rate : std::min(lim.rate, b.feed_deg_per_min / 60.0);
        s.profile = trapezoid_profile(lim.length, rate, lim.accel);
    }
    if (b.homing() && !b.alarm_code && setting(24) > 0 && setting(25) > 0)
        // limits.c: after the seek, pull off at $25, approach again at $24, pull off at $25;
        // a debounce wait ($26) after each of the four moves.
        s.hold_s = 2 * setting(27) / (setting(25) / 60.0) + setting(27) / (setting(24) / 60.0) +
                   4 * setting(26) / 1000.0;
    if (b.alarm_code) s.alarm_at = b.homing() ? s.duration() : 0.5 * s.duration();
    s.block = std::move(b);
    seg_ = std::move(s);
    state_ = running_state();
}

GrblState SimMachine::running_state() const {
    const SimBlock* b = seg_ ? &seg_->block : queue_.empty() ? nullptr : &queue_.front();
    if (!b) return GrblState::Idle;
    return b->homing() ? GrblState::Home : b->jog ? GrblState::Jog : GrblState::Run;
}

// GRBL's machine space is [-travel, 0]: the switch is at 0 when homing toward max, at
// -travel when homing toward min; the axis stops a pull-off inside. grblHAL's "set machine
// origin to 0" ($22 bit 3) makes that point 0 instead. Axes of no cycle keep their position.
void SimMachine::finish_homing(const SimBlock& b) {
    double pulloff = setting(27);
    bool origin_at_switch = flavor_ == GrblFlavor::GrblHal && (bits(22) & 8u);
    for (size_t i = 0; i < axis_count(); ++i) {
        if (!(b.homing_axes & (1u << i))) continue;
        double travel = setting(130 + static_cast<int>(i));
        bool to_min = homes_toward_min(i);
        double phys = to_min ? pulloff : -pulloff;
        pos_[i] = origin_at_switch ? 0.0 : to_min ? -travel + pulloff : -pulloff;
        phys_off_[i] = phys - pos_[i];
    }
    homed_ |= b.homing_axes;
    planned_ = pos_;
}

void SimMachine::finish_segment(SimClock::time_point now) {
    SimSegment done = std::move(*seg_);
    seg_.reset();
    pos_ = done.position_at(done.duration());
    prev_end_ = real_time(done, done.duration());
    if (!done.decel())
        for (auto [axis, d] : done.block.lose) pos_[axis] += d;
    if (done.block.homing()) {
        finish_homing(done.block);
        if (done.block.homing_last) {
            state_ = GrblState::Idle;
            if (listener_.homing_done) listener_.homing_done();
        }
        return;
    }
    switch (done.stop) {
        case SimStop::None:
            return;
        case SimStop::JogCancel:
            // The planner is flushed: every jog motion is dropped, the position is kept.
            std::erase_if(queue_, [](const SimBlock& b) { return b.jog; });
            planned_ = pos_;
            state_ = GrblState::Idle;
            sub_ = 0;
            return;
        case SimStop::Hold:
        case SimStop::Door: {
            // Ramped down: the rest of the block waits for the resume.
            SimBlock rest = done.block;
            rest.queued = now;
            queue_.push_front(std::move(rest));
            sub_ = state_ == GrblState::Door && door_ajar_ ? 1 : 0;
            return;
        }
    }
}

void SimMachine::update(SimClock::time_point now) {
    for (;;) {
        if (!seg_) {
            if (queue_.empty() || state_ == GrblState::Hold || state_ == GrblState::Door ||
                state_ == GrblState::Alarm)
                break;
            SimBlock b = std::move(queue_.front());
            queue_.pop_front();
            auto t0 = std::max(b.queued, prev_end_);
            start_segment(std::move(b), t0);
        }
        double t = rig_elapsed(*seg_, now);
        if (seg_->alarm_at >= 0 && t >= seg_->alarm_at) {
            stop_in_alarm(seg_->block.alarm_code, seg_->position_at(seg_->alarm_at));
            break;
        }
        if (t < seg_->duration()) break;
        finish_segment(now);
    }
    if (state_ == GrblState::Run || state_ == GrblState::Jog || state_ == GrblState::Idle)
        state_ = running_state();
}

void SimMachine::raise_alarm(int code, SimClock::time_point now) {
    stop_in_alarm(code, position(now));
}

void SimMachine::stop_in_alarm(int code, std::vector<double> at) {
    pos_ = std::move(at);
    planned_ = pos_;
    seg_.reset();
    queue_.clear();
    state_ = GrblState::Alarm;
    sub_ = 0;
    if (listener_.alarm) listener_.alarm(code);
}

void SimMachine::ramp_down(SimStop why, SimClock::time_point now) {
    double t = rig_elapsed(*seg_, now);
    SimSegment d;
    d.block = seg_->block;
    d.block.alarm_code = 0;
    d.start = seg_->position_at(t);
    d.dir = seg_->dir;
    d.stop = why;
    d.v0 = seg_->speed_at(t);
    d.a = seg_->profile.accel > 0 ? seg_->profile.accel : 1;
    d.t0 = now;
    seg_ = std::move(d);
}

void SimMachine::feed_hold(SimClock::time_point now) {
    update(now);
    if (state_ == GrblState::Jog) return jog_cancel(now);
    if (state_ == GrblState::Idle) {
        state_ = GrblState::Hold;
        sub_ = 0;
    } else if (state_ == GrblState::Run && seg_ && !seg_->decel()) {
        ramp_down(SimStop::Hold, now);
        state_ = GrblState::Hold;
        sub_ = 1;
    }
}

bool SimMachine::cycle_start(SimClock::time_point now) {
    bool ready = (state_ == GrblState::Hold || state_ == GrblState::Door) && sub_ == 0 && !seg_;
    if (!ready) return false;
    state_ = GrblState::Idle;
    prev_end_ = now;
    for (auto& b : queue_) b.queued = std::max(b.queued, now);
    update(now);
    return true;
}

void SimMachine::jog_cancel(SimClock::time_point now) {
    update(now);
    if (state_ != GrblState::Jog) return;
    if (seg_ && !seg_->decel()) {
        ramp_down(SimStop::JogCancel, now);
        std::erase_if(queue_, [](const SimBlock& b) { return b.jog; });
    } else if (!seg_) {
        std::erase_if(queue_, [](const SimBlock& b) { return b.jog; });
        planned_ = pos_;
        state_ = running_state();
    }
}

void SimMachine::door(bool ajar, SimClock::time_point now) {
    update(now);
    door_ajar_ = ajar;
    if (!ajar) {
        if (state_ == GrblState::Door && sub_ == 1) sub_ = 0;
        return;
    }
    switch (state_) {
        case GrblState::Home:
            raise_alarm(wire_code(GrblAlarm::HomingFailDoor), now);
            return;
        case GrblState::Run:
        case GrblState::Jog:
        case GrblState::Hold:
            if (seg_) {
                if (!seg_->decel()) ramp_down(SimStop::Door, now);
                seg_->stop = SimStop::Door;
                state_ = GrblState::Door;
                sub_ = 2;
                return;
            }
            [[fallthrough]];
        case GrblState::Idle:
        case GrblState::Door:
            state_ = GrblState::Door;
            sub_ = 1;
            return;
        default:
            return;
    }
}

int SimMachine::reset(SimClock::time_point now) {
    update(now);
    int alarm = 0;
    if (seg_)
        alarm = wire_code(state_ == GrblState::Home ? GrblAlarm::HomingFailReset
                                                    : GrblAlarm::AbortCycle);
    pos_ = position(now);
    seg_.reset();
    queue_.clear();
    planned_ = pos_;
    outputs_.all_off();
    sub_ = 0;
    if (alarm) state_ = GrblState::Alarm;
    // grblHAL forgets what was homed when a reset loses the position ($676 bit 0).
    if (alarm && flavor_ == GrblFlavor::GrblHal) homed_ = 0;
    if (state_ != GrblState::Alarm) state_ = GrblState::Idle;
    if (state_ == GrblState::Idle && door_ajar_) {
        state_ = GrblState::Door;
        sub_ = 1;
    }
    return alarm;
}

}  // namespace btf
