// The machine inside a simulated GRBL controller: its axes and $ settings, the planner queue,
// coordinated motion timed by rig/motion.h (sped up by a time scale), jogging and jog cancel,
// the homing cycles against simulated switches, the travel limits, feed hold, the safety
// door and resume, alarms, power-up, and the coolant/spindle/aux outputs. It knows nothing of
// lines or bytes; what it has to say (a finished homing cycle, an alarm) goes to the listener
// the interpreter installs.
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
#include "rig/grbl_sim_settings.h"
#include "rig/grbl_simulator.h"
#include "rig/motion.h"

namespace btf {

using SimClock = std::chrono::steady_clock;

/// A queued motion: a G0/G1 target, a $J= jog, or one cycle of $H.
struct SimBlock {
    std::vector<double> target;
    bool rapid = true;
    double feed_deg_per_min = 0;
    bool jog = false;
    unsigned homing_axes = 0;  ///< a homing cycle: the board axes it homes (bit i: axis i)
    bool homing_last = false;  ///< the last cycle of its $H
    int alarm_code = 0;        ///< injected ALARM halfway through (homing: at the end)
    std::vector<std::pair<size_t, double>> lose;  ///< injected lost steps at the end
    SimClock::time_point queued;
    bool homing() const { return homing_axes != 0; }
};

/// Why a segment is a ramp down rather than a planned move.
enum class SimStop { None, Hold, JogCancel, Door };

/// The motion being executed: position = start + dir * s(t), t in rig (unscaled) seconds.
struct SimSegment {
    SimBlock block;
    std::vector<double> start, dir;
    TrapezoidProfile profile;
    SimStop stop = SimStop::None;  ///< a ramp down from v0 at accel a
    double v0 = 0, a = 0;
    double hold_s = 0;  ///< stands at the end this long (homing's locate passes)
    SimClock::time_point t0;
    double alarm_at = -1;

    bool decel() const { return stop != SimStop::None; }
    double duration() const { return decel() ? v0 / a : profile.duration() + hold_s; }
    double distance_at(double t) const;
    double speed_at(double t) const;
    std::vector<double> position_at(double t) const;
};

/// The flood/mist coolant, the spindle and the aux outputs, with a log of every change.
class SimOutputs {
  public:
    explicit SimOutputs(SimClock::time_point t_start) : t_start_(t_start) {}
    /// M7 (mist on), M8 (flood on) or M9 (both off).
    void coolant(int m);
    /// M3 (clockwise), M4 (counter-clockwise) or M5 (off) at `rpm`.
    void spindle(int m, double rpm);
    void aux(int pin, bool on);
    void all_off();
    bool flood() const { return flood_; }
    bool mist() const { return mist_; }
    int spindle_mode() const { return spindle_; }  ///< 3, 4 or 5
    double spindle_rpm() const { return spindle_ == 5 ? 0 : rpm_; }
    /// Status-report letters: "S"/"C" spindle, "F" flood, "M" mist.
    std::string accessories() const;
    /// True once after a change (GRBL reports overrides and accessories right after one).
    bool take_changed() { return std::exchange(changed_, false); }
    const std::vector<SimulatedOutputEvent>& events() const { return events_; }

  private:
    void record(const std::string& output, bool on);
    SimClock::time_point t_start_;
    bool flood_ = false, mist_ = false;
    int spindle_ = 5;
    double rpm_ = 0;
    std::set<int> aux_on_;
    bool changed_ = false;
    std::vector<SimulatedOutputEvent> events_;
};

class SimMachine {
  public:
    /// What the machine reports: a $H that completed, an alarm it raised.
    struct Listener {
        std::function<void()> homing_done;
        std::function<void(int code)> alarm;
    };

    explicit SimMachine(const GrblSimulatorOptions& options);
    void set_listener(Listener listener) { listener_ = std::move(listener); }

    GrblFlavor flavor() const { return flavor_; }
    /// Board axis letters in GRBL order ("XYZA"): every letter up to the highest one used.
    const std::string& letters() const { return letters_; }
    size_t axis_count() const { return letters_.size(); }
    double time_scale() const { return time_scale_; }
    int planner_blocks() const { return planner_blocks_; }

    GrblState state() const { return state_; }
    /// Hold:0/1 (1 while ramping down), Door:0..3 (0 closed and ready, 1 ajar, 2 stopping).
    int substate() const { return sub_; }
    bool idle_or_alarm() const { return state_ == GrblState::Idle || state_ == GrblState::Alarm; }
    /// $X: leaves Alarm without homing; true when it was in Alarm.
    bool unlock();
    /// Enters Alarm where it stands (grblHAL's "homing required" after a reset).
    void lock_in_alarm() { state_ = GrblState::Alarm; }
    /// Power off and on: position 0 where the axes stand, nothing queued, outputs off,
    /// nothing homed; locked in Alarm when the settings ask for homing at power-up.
    void power_up(SimClock::time_point now);

    // --- settings -------------------------------------------------------------------------
    SimSettings& settings() { return settings_; }
    const SimSettings& settings() const { return settings_; }
    double setting(int number) const { return settings_.get(number); }
    bool homing_enabled() const { return bits(22) & 1u; }
    /// grblHAL $22 bit 2: power-up (and, without bit 6, every reset) locks until homed.
    bool homing_init_lock() const;
    /// $23: axis i homes toward its minimum (its switch at machine -travel).
    bool homes_toward_min(size_t i) const;
    bool reports_wpos() const { return (bits(10) & 1u) == 0; }
    unsigned bits(int number) const;
    const std::vector<double>& work_offset() const { return wco_; }
    /// The homing cycles $H runs: axis masks in order (grblHAL $44.., GRBL Z then XY then the
    /// other axes); empty masks are skipped.
    std::vector<unsigned> homing_cycles() const;
    /// Every axis some cycle homes.
    unsigned homing_mask() const;
    unsigned homed_mask() const { return homed_; }
    /// Where homing left each axis (0 for an axis not homed).
    std::vector<double> home_position() const;

    // --- motion ---------------------------------------------------------------------------
    bool busy() const { return seg_.has_value() || !queue_.empty(); }
    bool moving() const { return seg_.has_value(); }
    bool cancelling_jog() const { return seg_ && seg_->stop == SimStop::JogCancel; }
    int free_blocks() const;
    /// Where the last queued move ends (machine coordinates).
    const std::vector<double>& planned() const { return planned_; }
    /// The soft limits ($20) refuse `target`: outside [-travel, 0] on some axis (grblHAL:
    /// on a homed axis, within its work envelope).
    bool outside_travel(const std::vector<double>& target) const;
    /// `target` moved inside the soft limits (grblHAL's $40: jogs stop at the travel).
    std::vector<double> clamp_to_travel(std::vector<double> target) const;
    void queue_move(SimBlock block);
    /// Queues $H's cycles (or one cycle of just `axes`); an injected `alarm_code` fires when
    /// the last one ends.
    void queue_homing(int alarm_code, SimClock::time_point now, unsigned axes = 0);
    /// Advances the motion to `now`: starts queued blocks, finishes segments, raises alarms.
    void update(SimClock::time_point now);
    std::vector<double> position(SimClock::time_point now) const;
    /// The current path speed in deg/min.
    double speed(SimClock::time_point now) const;
    /// The next moment update() has something to do (a segment end or an injected alarm).
    std::optional<SimClock::time_point> next_event() const;
    /// Stops everything where it is now and enters Alarm.
    void raise_alarm(int code, SimClock::time_point now);
    /// '!': ramps a running motion down into Hold (Hold:0 at once when idle); a jog is
    /// cancelled instead; ignored while homing or in Alarm.
    void feed_hold(SimClock::time_point now);
    /// '~': continues from Hold:0 or a closed Door:0; true when it did.
    bool cycle_start(SimClock::time_point now);
    /// 0x85: ramps a jog down and drops every jog motion queued behind it.
    void jog_cancel(SimClock::time_point now);
    /// The safety door opened or closed.
    void door(bool ajar, SimClock::time_point now);
    bool door_ajar() const { return door_ajar_; }
    /// 0x18: stops at once where it is, drops the queue and turns every output off. Returns
    /// the alarm that leaves it in (3 if it was moving, 6 while homing), or 0.
    int reset(SimClock::time_point now);

    SimOutputs& outputs() { return outputs_; }
    const SimOutputs& outputs() const { return outputs_; }

  private:
    void init_settings(const GrblSimulatorOptions& o);
    void start_segment(SimBlock b, SimClock::time_point t0);
    void plan_homing(SimBlock& b, std::vector<double>& delta, std::vector<AxisDynamics>& dyn);
    void finish_homing(const SimBlock& b);
    void finish_segment(SimClock::time_point now);
    void ramp_down(SimStop why, SimClock::time_point now);
    void stop_in_alarm(int code, std::vector<double> at);
    /// Axis i's soft-limit range; false when the flavour does not limit it.
    bool envelope(size_t i, double& lo, double& hi) const;
    GrblState running_state() const;
    AxisDynamics dynamics(size_t i) const;
    SimClock::time_point real_time(const SimSegment& s, double rig_t) const;
    double rig_elapsed(const SimSegment& s, SimClock::time_point now) const;

    GrblFlavor flavor_;
    std::string letters_;
    double time_scale_ = 1;
    int planner_blocks_ = 15;
    SimSettings settings_;
    Listener listener_;
    GrblState state_ = GrblState::Idle;
    int sub_ = 0;
    bool door_ajar_ = false;
    unsigned homed_ = 0;
    /// Which end each axis' switch is at: the end $23 said when the board was built. A $23
    /// changed later makes $H seek the other way, where no switch is (ALARM:9).
    std::vector<bool> switch_at_min_;
    /// pos_ + phys_off_ is where an axis really is, measured from its switch.
    std::vector<double> pos_, phys_off_, wco_, planned_;
    std::deque<SimBlock> queue_;
    std::optional<SimSegment> seg_;
    SimClock::time_point prev_end_{};
    SimOutputs outputs_;
};

}  // namespace btf
