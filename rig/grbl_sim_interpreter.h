// The protocol side of a simulated GRBL controller: the receive buffer, real-time bytes
// (? ! ~ 0x18), line handling with grblHAL's error latch, G-code and '$' commands turned into
// machine actions, status reports, the banner, and the injected faults, each producing the
// responses a GRBL 1.1 / grblHAL board would send.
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

    /// The welcome banner (and the unlock hint in Alarm), as after a reset.
    void banner();
    /// A new client: forgets what the previous one left in the receive buffer.
    void on_connect();
    /// Bytes from the client: real-time commands act at once, the rest fills the buffer.
    void on_bytes(std::string_view bytes, SimClock::time_point now);
    /// Runs what can run now: ends dwells and stalls, retries a waiting line, executes
    /// buffered lines until one has to wait.
    void service(SimClock::time_point now);
    /// The next moment service() has something to do, if any (dwell or stall end).
    std::optional<SimClock::time_point> next_event() const;
    long lines_received() const { return line_no_; }

  private:
    enum class Outcome { Done, Wait };

    void emit(const std::string& line);
    void error(int code);
    void error(GrblError e) { error(wire_code(e)); }
    void on_alarm(int code);
    void on_line(const std::string& raw, SimClock::time_point now);
    bool apply_line_faults(const std::vector<GrblFault>& faults, SimClock::time_point now);
    void execute(const std::string& s, const std::vector<GrblFault>& faults,
                 SimClock::time_point now);
    Outcome run_gcode(const std::string& s, const std::vector<GrblFault>& faults,
                      SimClock::time_point now);
    void set_outputs(const SimGcodeBlock& b);
    void queue_move(const SimGcodeBlock& b, int mode, const std::vector<GrblFault>& faults,
                    SimClock::time_point now);
    void run_system(const std::string& s, const std::vector<GrblFault>& faults,
                    SimClock::time_point now);
    void report_build_info();
    void home(const std::vector<GrblFault>& faults, SimClock::time_point now);
    bool set_setting(const std::string& s);
    bool blocked() const;
    void soft_reset();
    std::string status_report(SimClock::time_point now);

    const GrblSimulatorOptions& opt_;
    SimMachine& machine_;
    Link link_;
    FaultSchedule faults_;

    std::string rx_;
    /// A line waiting for the motion (or a planner block) before it can run.
    std::optional<std::pair<std::string, std::vector<GrblFault>>> held_;
    bool critical_ = false;  ///< "Reset to continue": ignores lines until 0x18
    int latched_ = 0;        ///< grblHAL's latched error code, 0 when none
    bool dwelling_ = false;
    SimClock::time_point dwell_until_{};
    bool stalled_ = false, capturing_ = false;
    SimClock::time_point stall_until_{};
    std::string stalled_output_;
    long line_no_ = 0;
    long status_reports_ = 0;
    // G-code modal state.
    bool absolute_ = true;
    int motion_mode_ = 0;
    double feed_ = 0;
};

}  // namespace btf
