// The protocol side of a simulated GRBL controller: the receive buffer, real-time bytes
// (? ! ~ 0x18 0x84 0x85, grblHAL's 0x80-0x82), line handling with grblHAL's error latch,
// G-code, `$J=` jogs and '$' commands turned into machine actions, soft limits and the
// critical lock after a limit alarm, status reports with the flavour's fields and refresh
// counters, banners on reset and power-up, and the injected faults, each producing the
// responses a GRBL 1.1h or grblHAL board would send.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "rig/grbl_fault.h"
#include "rig/grbl_sim_gcode.h"
#include "rig/grbl_sim_machine.h"
#include "rig/grbl_simulator.h"

namespace btf {

class SimInterpreter {
  public:
    /// Where the responses go, and how the connection is dropped (an injected fault).
    struct Link {
        std::function<void(std::string_view bytes)> write;
        std::function<void()> drop;
    };

    SimInterpreter(const GrblSimulatorOptions& options, SimMachine& machine, Link link);
    SimInterpreter(const SimInterpreter&) = delete;
    SimInterpreter& operator=(const SimInterpreter&) = delete;

    /// What the board prints when it has just powered up (to whoever is listening).
    void boot();
    /// Power off and on: the machine forgets its position and state, the settings stay.
    void power_up(SimClock::time_point now);
    /// A new client (pty opened, TCP connected): forgets what the previous one left in the
    /// receive buffer; resets the board when it resets on connect (GRBL on an Arduino).
    void on_connect(SimClock::time_point now);
    /// Bytes from the client: real-time commands act at once, the rest fills the buffer.
    void on_bytes(std::string_view bytes, SimClock::time_point now);
    /// The safety-door switch.
    void door(bool open, SimClock::time_point now);
    /// Runs what can run now: ends dwells and stalls, retries a waiting line, executes
    /// buffered lines until one has to wait.
    void service(SimClock::time_point now);
    /// The next moment service() has something to do, if any (dwell or stall end).
    std::optional<SimClock::time_point> next_event() const;
    long lines_received() const { return line_no_; }

  private:
    enum class Outcome { Done, Wait };
    using Faults = std::vector<GrblFault>;

    bool grbl() const { return flavor_ == GrblFlavor::Grbl11; }
    void emit(const std::string& line);
    void error(int code);
    void error(GrblError e) { error(wire_code(e)); }
    void on_alarm(int code);
    void on_homing_done();
    void realtime(unsigned char c, SimClock::time_point now);
    void on_line(const std::string& raw, SimClock::time_point now);
    bool apply_line_faults(const Faults& faults, SimClock::time_point now);
    void execute(const std::string& s, const Faults& faults, SimClock::time_point now);
    void execute_critical(const std::string& s, const Faults& faults, SimClock::time_point now);
    Outcome run_line(const std::string& s, const Faults& faults, SimClock::time_point now);
    Outcome run_gcode(const std::string& s, const Faults& faults, SimClock::time_point now);
    Outcome run_jog(const std::string& s, SimClock::time_point now);
    void set_outputs(const SimGcodeBlock& b);
    std::vector<double> target_of(const SimGcodeBlock& b, bool absolute, double unit) const;
    bool refuse_soft_limit(const std::vector<double>& target, SimClock::time_point now);
    void queue_move(std::vector<double> target, bool rapid, const Faults& faults,
                    SimClock::time_point now);
    void run_system(const std::string& s, const Faults& faults, SimClock::time_point now);
    void report_build_info();
    void report_ngc_parameters();
    void report_gcode_modes();
    /// $H (every cycle), or grblHAL's $HX.. (those `axes` only).
    void home(const Faults& faults, SimClock::time_point now, unsigned axes = 0);
    void unlock();
    void store_setting(const std::string& s);
    bool blocked() const;
    /// 0x18: stops the machine, answers what GRBL answers, clears the line state, banner.
    void soft_reset(SimClock::time_point now);
    /// Forgets every line and G-code state, as the firmware's reset does.
    void clear_line_state();
    /// The banner and what the state adds to it (unlock hint, grblHAL's homing lock).
    void startup_messages(bool cold);
    std::string status_report(SimClock::time_point now, bool homing = false);
    /// grblHAL's 0x87: every field, the alarm code, the critical lock.
    std::string full_report(SimClock::time_point now);
    std::string homed_field() const;
    void answer_status(SimClock::time_point now);

    const GrblSimulatorOptions& opt_;
    GrblFlavor flavor_;
    bool reset_on_connect_;
    size_t rx_capacity_;
    int rx_reported_;  ///< what $I and Bf: say the buffer holds
    SimMachine& machine_;
    Link link_;
    FaultSchedule faults_;

    std::string rx_;
    /// A line waiting for the motion (or a planner block, or a jog cancel) before it runs.
    std::optional<std::pair<std::string, Faults>> held_;
    bool critical_ = false;        ///< "Reset to continue" after a hard or soft limit alarm
    bool limit_pending_ = false;   ///< a soft-limit line waits for the hold, then ALARM:2
    bool limit_line_ = false;      ///< the soft-limit line owes its ok (GRBL sends it after reset)
    bool homing_ = false;          ///< $H in progress: answered when it ends
    bool report_pending_ = false;  ///< a '?' that came while homing, answered after it
    int latched_ = 0;              ///< grblHAL's latched error code, 0 when none
    bool dwelling_ = false;
    SimClock::time_point dwell_until_{};
    bool stalled_ = false, capturing_ = false;
    SimClock::time_point stall_until_{};
    std::string stalled_output_;
    long line_no_ = 0;
    // Status report refresh counters (report.c), and grblHAL's extra fields.
    int wco_counter_ = 0, ovr_counter_ = 0;
    bool wco_delayed_ = false, show_accessories_ = false, report_homed_ = false;
    bool first_report_ = true;  ///< grblHAL's first report after a reset adds A: and TLR:
    int alarm_ = 0;             ///< the alarm the board is in (grblHAL reports it)
    // Line ends: grblHAL takes "\r\n" as one, unless the G-code line before it failed.
    char last_eol_ = 0;
    bool gcode_failed_ = false;
    // G-code modal state.
    bool absolute_ = true, inches_ = false;
    int motion_mode_ = 0;
    double feed_ = 0, rpm_ = 0;
};

}  // namespace btf
