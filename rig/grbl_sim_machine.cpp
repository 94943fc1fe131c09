#include "rig/grbl_sim_machine.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string_view>

#include "core/error.h"

namespace btf {

namespace {

constexpr std::string_view kAxisOrder = "XYZABC";

SimClock::duration seconds_d(double s) {
    return std::chrono::duration_cast<SimClock::duration>(std::chrono::duration<double>(s));
}

/// Settings GRBL reports as integers (flags, masks, counts); the others have three decimals.
bool integer_setting(int k) {
    return (k >= 0 && k <= 6) || k == 10 || k == 13 || (k >= 20 && k <= 23) || k == 26 || k == 32;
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
    if (!decel) return profile.distance_at(t);
    t = std::clamp(t, 0.0, duration());
    return v0 * t - 0.5 * a * t * t;
}

double SimSegment::speed_at(double t) const {
    if (decel) return std::max(0.0, v0 - a * t);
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
    for (int p : aux_on_) record(fmt::format("aux{}", p), false);
    aux_on_.clear();
}

std::string SimOutputs::accessories() const {
    return std::string(flood_ ? "F" : "") + (mist_ ? "M" : "");
}

// ---------------------------------------------------------------------------------------------
// Axes and settings

SimMachine::SimMachine(const GrblSimulatorOptions& o)
    : letters_(board_letters(o.axes)),
      time_scale_(o.time_scale),
      planner_blocks_(o.planner_blocks),
      outputs_(SimClock::now()) {
    init_settings(o);
    pos_.assign(axis_count(), 0.0);
    planned_ = pos_;
    wco_ = o.work_offset;
    wco_.resize(axis_count(), 0.0);
    // Power-up with homing enabled: locked in Alarm until $H or $X, as GRBL's HOMING_INIT_LOCK.
    state_ = o.homing_enabled ? GrblState::Alarm : GrblState::Idle;
}

void SimMachine::init_settings(const GrblSimulatorOptions& o) {
    settings_ = {{0, 10},
                 {1, 25},
                 {2, 0},
                 {3, 0},
                 {4, 0},
                 {5, 0},
                 {6, 0},
                 {10, o.report_wpos ? 0.0 : 1.0},
                 {11, 0.010},
                 {12, 0.002},
                 {13, 0},
                 {20, 0},
                 {21, 0},
                 {22, o.homing_enabled ? 1.0 : 0.0},
                 {23, 0},
                 {24, 100},
                 {25, o.homing_seek_deg_per_min},
                 {26, 250},
                 {27, o.homing_pulloff_deg},
                 {30, 1000},
                 {31, 0},
                 {32, 0}};
    SimulatedAxis fallback;  // a letter below the highest one used, not configured
    phys_off_.assign(axis_count(), fallback.start_offset_deg);
    for (size_t i = 0; i < axis_count(); ++i) {
        const SimulatedAxis* a = &fallback;
        for (const auto& c : o.axes)
            if (c.letter == letters_[i]) a = &c;
        int k = static_cast<int>(i);
        settings_[100 + k] = a->steps_per_deg;
        settings_[110 + k] = a->max_rate_deg_per_min;
        settings_[120 + k] = a->accel_deg_per_s2;
        settings_[130 + k] = a->travel_deg;
        phys_off_[i] = a->start_offset_deg;
    }
    for (auto [n, v] : o.settings) settings_[n] = v;
    if (!o.homing_enabled) settings_[20] = 0;  // GRBL refuses soft limits without homing
    // The switch is at physical 0; at power-up the axis sits start_offset inside its travel.
    for (size_t i = 0; i < axis_count(); ++i)
        if (!homes_toward_min(i)) phys_off_[i] = -phys_off_[i];
}

bool SimMachine::homes_toward_min(size_t i) const {
    return (static_cast<unsigned>(setting(23)) >> i) & 1u;
}

std::vector<std::string> SimMachine::settings_report() const {
    std::vector<std::string> lines;
    for (auto [k, v] : settings_)
        lines.push_back(integer_setting(k) ? fmt::format("${}={}", k, static_cast<int>(v))
                                           : fmt::format("${}={:.3f}", k, v));
    return lines;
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

// ---------------------------------------------------------------------------------------------
// Motion

int SimMachine::free_blocks() const {
    return planner_blocks_ - static_cast<int>(queue_.size()) - (seg_ ? 1 : 0);
}

void SimMachine::queue_move(SimBlock block) {
    planned_ = block.target;
    queue_.push_back(std::move(block));
}

void SimMachine::queue_homing(int alarm_code, SimClock::time_point now) {
    state_ = GrblState::Idle;
    SimBlock b;
    b.homing = true;
    b.queued = now;
    b.alarm_code = alarm_code;
    queue_.push_back(std::move(b));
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

// The homing cycle seeks every axis to its switch (at the physical zero) and pulls off back
// into the travel; a switch that is not within reach of the search is GRBL's alarm 9.
void SimMachine::plan_homing(SimBlock& b, std::vector<double>& delta,
                             std::vector<AxisDynamics>& dyn) {
    double pulloff = setting(27), seek = setting(25) / 60.0;
    bool found = true;
    for (size_t i = 0; i < axis_count(); ++i) {
        double phys = pos_[i] + phys_off_[i];
        found &= std::abs(phys) <= 1.5 * setting(130 + static_cast<int>(i));
        delta[i] = (homes_toward_min(i) ? pulloff : -pulloff) - phys;
        dyn[i].max_rate = seek;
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
    if (b.homing)
        plan_homing(b, delta, dyn);
    else
        for (size_t i = 0; i < axis_count(); ++i) delta[i] = b.target[i] - pos_[i];
    PathLimits lim = coordinated_limits(delta, dyn);
    s.dir.assign(axis_count(), 0.0);
    if (lim.length > 0) {
        for (size_t i = 0; i < axis_count(); ++i) s.dir[i] = delta[i] / lim.length;
        double rate =
            b.rapid || b.homing ? lim.rate : std::min(lim.rate, b.feed_deg_per_min / 60.0);
        s.profile = trapezoid_profile(lim.length, rate, lim.accel);
    }
    if (b.alarm_code) s.alarm_at = b.homing ? s.duration() : 0.5 * s.duration();
    s.block = std::move(b);
    seg_ = std::move(s);
    state_ = seg_->block.homing ? GrblState::Home : GrblState::Run;
}

void SimMachine::finish_segment(SimClock::time_point now) {
    SimSegment done = std::move(*seg_);
    seg_.reset();
    pos_ = done.position_at(done.duration());
    prev_end_ = real_time(done, done.duration());
    if (!done.decel)
        for (auto [axis, d] : done.block.lose) pos_[axis] += d;
    if (done.block.homing) {
        // GRBL's machine space is [-travel, 0]: the switch is at 0 when homing toward max,
        // at -travel when homing toward min; the axis stops a pull-off inside.
        double pulloff = setting(27);
        for (size_t i = 0; i < axis_count(); ++i) {
            double travel = setting(130 + static_cast<int>(i));
            bool to_min = homes_toward_min(i);
            pos_[i] = to_min ? -travel + pulloff : -pulloff;
            phys_off_[i] = to_min ? travel : 0.0;
        }
        planned_ = pos_;
        state_ = GrblState::Idle;
        if (listener_.homing_done) listener_.homing_done();
    } else if (done.decel) {
        // A feed hold ramped down: the rest of the block waits for the resume.
        hold_sub_ = 0;
        SimBlock rest = done.block;
        rest.queued = now;
        queue_.push_front(std::move(rest));
    }
}

void SimMachine::update(SimClock::time_point now) {
    for (;;) {
        if (!seg_) {
            if (queue_.empty() || state_ == GrblState::Hold || state_ == GrblState::Alarm) break;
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
    if (state_ == GrblState::Run || state_ == GrblState::Idle)
        state_ = busy() ? GrblState::Run : GrblState::Idle;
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
    if (listener_.alarm) listener_.alarm(code);
}

void SimMachine::feed_hold(SimClock::time_point now) {
    if (state_ == GrblState::Idle) {
        state_ = GrblState::Hold;
        hold_sub_ = 0;
    }
    if (state_ != GrblState::Run || !seg_ || seg_->decel) return;
    double t = rig_elapsed(*seg_, now);
    SimSegment d;
    d.block = seg_->block;
    d.block.alarm_code = 0;
    d.start = seg_->position_at(t);
    d.dir = seg_->dir;
    d.decel = true;
    d.v0 = seg_->speed_at(t);
    d.a = seg_->profile.accel > 0 ? seg_->profile.accel : 1;
    d.t0 = now;
    seg_ = std::move(d);
    state_ = GrblState::Hold;
    hold_sub_ = 1;
}

void SimMachine::resume(SimClock::time_point now) {
    if (state_ != GrblState::Hold || hold_sub_ != 0) return;
    state_ = GrblState::Idle;
    prev_end_ = now;
    update(now);
}

void SimMachine::reset() {
    bool moving = seg_.has_value() && state_ != GrblState::Hold;
    seg_.reset();
    queue_.clear();
    planned_ = pos_;
    outputs_.all_off();
    if (moving) {
        state_ = GrblState::Alarm;
        if (listener_.alarm) listener_.alarm(wire_code(GrblAlarm::AbortCycle));
    } else if (state_ != GrblState::Alarm) {
        state_ = GrblState::Idle;
    }
}

}  // namespace btf
