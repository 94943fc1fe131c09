// The machine inside a simulated GRBL controller: its axes and $ settings, the planner queue,
// coordinated motion timed by rig/motion.h (sped up by a time scale), the homing cycle against
// simulated switches, feed hold and resume, alarms, and the coolant/aux outputs. It knows
// nothing of lines or bytes; what it has to say (a finished homing cycle, an alarm) goes to
// the listener the interpreter installs.
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "rig/grbl_codes.h"
#include "rig/grbl_protocol.h"
#include "rig/grbl_simulator.h"
#include "rig/motion.h"

namespace btf {

using SimClock = std::chrono::steady_clock;

/// A queued motion: a G0/G1 target, or the homing cycle.
struct SimBlock {
    std::vector<double> target;
    bool rapid = true;
    double feed_deg_per_min = 0;
    bool homing = false;
    int alarm_code = 0;                           ///< injected ALARM halfway through
    std::vector<std::pair<size_t, double>> lose;  ///< injected lost steps at the end
    SimClock::time_point queued;
};

/// The motion being executed: position = start + dir * s(t), t in rig (unscaled) seconds.
struct SimSegment {
    SimBlock block;
    std::vector<double> start, dir;
    TrapezoidProfile profile;
    bool decel = false;  ///< a feed-hold ramp down from v0 at accel a
    double v0 = 0, a = 0;
    SimClock::time_point t0;
    double alarm_at = -1;

    double duration() const { return decel ? v0 / a : profile.duration(); }
    double distance_at(double t) const;
    double speed_at(double t) const;
    std::vector<double> position_at(double t) const;
};

/// The flood/mist coolant and aux outputs, with a log of every change.
class SimOutputs {
  public:
    explicit SimOutputs(SimClock::time_point t_start) : t_start_(t_start) {}
    /// M7 (mist on), M8 (flood on) or M9 (both off).
    void coolant(int m);
    void aux(int pin, bool on);
    void all_off();
    bool flood() const { return flood_; }
    /// Status-report letters: "F" flood, "M" mist.
    std::string accessories() const;
    /// True once after a change (GRBL reports accessories right after they change).
    bool take_changed() { return std::exchange(changed_, false); }
    const std::vector<SimulatedOutputEvent>& events() const { return events_; }

  private:
    void record(const std::string& output, bool on);
    SimClock::time_point t_start_;
    bool flood_ = false, mist_ = false;
    std::set<int> aux_on_;
    bool changed_ = true;
    std::vector<SimulatedOutputEvent> events_;
};

class SimMachine {
  public:
    /// What the machine reports: a homing cycle that completed, an alarm it raised.
    struct Listener {
        std::function<void()> homing_done;
        std::function<void(int code)> alarm;
    };

    explicit SimMachine(const GrblSimulatorOptions& options);
    void set_listener(Listener listener) { listener_ = std::move(listener); }

    /// Board axis letters in GRBL order ("XYZA"): every letter up to the highest one used.
    const std::string& letters() const { return letters_; }
    size_t axis_count() const { return letters_.size(); }
    double time_scale() const { return time_scale_; }
    int planner_blocks() const { return planner_blocks_; }

    GrblState state() const { return state_; }
    int hold_substate() const { return hold_sub_; }
    bool idle_or_alarm() const { return state_ == GrblState::Idle || state_ == GrblState::Alarm; }
    /// $X: leaves Alarm without homing; true when it was in Alarm.
    bool unlock();

    // --- settings -------------------------------------------------------------------------
    double setting(int number) const { return settings_.at(number); }
    bool has_setting(int number) const { return settings_.count(number) > 0; }
    void set_setting(int number, double value) { settings_[number] = value; }
    /// The `$$` report, one "$N=value" line per setting.
    std::vector<std::string> settings_report() const;
    bool homing_enabled() const { return static_cast<int>(setting(22)) & 1; }
    /// $23: axis i homes toward its minimum (its switch at machine -travel).
    bool homes_toward_min(size_t i) const;
    bool reports_wpos() const { return setting(10) == 0; }
    const std::vector<double>& work_offset() const { return wco_; }

    // --- motion ---------------------------------------------------------------------------
    bool busy() const { return seg_.has_value() || !queue_.empty(); }
    int free_blocks() const;
    /// Where the last queued move ends (machine coordinates).
    const std::vector<double>& planned() const { return planned_; }
    void queue_move(SimBlock block);
    /// Queues $H; an injected `alarm_code` fires when the cycle ends.
    void queue_homing(int alarm_code, SimClock::time_point now);
    /// Advances the motion to `now`: starts queued blocks, finishes segments, raises alarms.
    void update(SimClock::time_point now);
    std::vector<double> position(SimClock::time_point now) const;
    /// The current path speed in deg/min.
    double speed(SimClock::time_point now) const;
    /// The next moment update() has something to do (a segment end or an injected alarm).
    std::optional<SimClock::time_point> next_event() const;
    /// Stops everything where it is now and enters Alarm.
    void raise_alarm(int code, SimClock::time_point now);
    void feed_hold(SimClock::time_point now);
    void resume(SimClock::time_point now);
    /// 0x18: stops at once (ALARM:3 if it was moving) and turns every output off.
    void reset();

    SimOutputs& outputs() { return outputs_; }
    const SimOutputs& outputs() const { return outputs_; }

  private:
    void init_settings(const GrblSimulatorOptions& o);
    void start_segment(SimBlock b, SimClock::time_point t0);
    void plan_homing(SimBlock& b, std::vector<double>& delta, std::vector<AxisDynamics>& dyn);
    void finish_segment(SimClock::time_point now);
    void stop_in_alarm(int code, std::vector<double> at);
    AxisDynamics dynamics(size_t i) const;
    SimClock::time_point real_time(const SimSegment& s, double rig_t) const;
    double rig_elapsed(const SimSegment& s, SimClock::time_point now) const;

    std::string letters_;
    double time_scale_ = 1;
    int planner_blocks_ = 16;
    std::map<int, double> settings_;
    Listener listener_;
    GrblState state_ = GrblState::Idle;
    int hold_sub_ = 0;
    std::vector<double> pos_, phys_off_, wco_, planned_;
    std::deque<SimBlock> queue_;
    std::optional<SimSegment> seg_;
    SimClock::time_point prev_end_{};
    SimOutputs outputs_;
};

}  // namespace btf
