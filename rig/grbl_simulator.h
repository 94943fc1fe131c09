// A virtual grblHAL-compatible motion controller that speaks the GRBL 1.1 line protocol on a
// pseudo-terminal and/or a loopback TCP port: banner, $$ settings, G90/G91, G0/G1 F, G4,
// G53, $H homing against simulated home switches, $X, real-time ? ! ~ 0x18, status reports,
// alarms, coolant and aux outputs, with motion timed by rig/motion.h's coordinated model
// (sped up by a time scale) and injectable faults. Runs on its own thread; usable in-process
// from tests and as `btf rig simulate`. This facade composes the pieces: the endpoints
// (grbl_sim_endpoints.h), the machine (grbl_sim_machine.h), the interpreter
// (grbl_sim_interpreter.h, with grbl_sim_gcode.h) and the fault schedule (grbl_fault.h).
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rig/grbl_fault.h"
#include "rig/grbl_protocol.h"
#include "rig/rig_model.h"

namespace btf {

/// One simulated axis, in degrees (GRBL's "mm" are the rig's degrees).
struct SimulatedAxis {
    char letter = 'X';
    double steps_per_deg = 80;           ///< $100..
    double max_rate_deg_per_min = 3600;  ///< $110..
    double accel_deg_per_s2 = 90;        ///< $120..
    double travel_deg = 720;             ///< $130..
    /// Where the axis really sits at power-up, measured from its home position (what homing
    /// has to travel to find the switch).
    double start_offset_deg = 5;
};

struct GrblSimulatorOptions {
    /// The board's axes; any letters of X Y Z A B C. Settings are numbered by GRBL's fixed
    /// order ($100 X, $101 Y, $102 Z, $103 A, ...); missing lower letters get defaults.
    std::vector<SimulatedAxis> axes;
    double time_scale = 1;  ///< motion, dwell and homing run this many times faster
    bool homing_enabled = true;
    double homing_seek_deg_per_min = 1800;  ///< $25
    double homing_pulloff_deg = 1;          ///< $27
    int rx_buffer_bytes = 128;              ///< serial receive buffer (GRBL 1.1: 128)
    int planner_blocks = 16;
    bool report_wpos = false;         ///< $10=0: WPos + WCO instead of MPos
    std::vector<double> work_offset;  ///< G54 offset per axis (for WPos/G90 without G53)
    bool error_latch = true;          ///< grblHAL: repeat an error until a blank line/$/reset
    std::string banner = "GrblHAL 1.1f ['$' or '$HELP' for help]";
    bool pty = true;       ///< serve a pseudo-terminal
    std::string pty_link;  ///< optional symlink to the pty slave
    bool tcp = false;      ///< serve TCP on 127.0.0.1
    int tcp_port = 0;      ///< 0: any free port
    std::vector<GrblFault> faults;
    /// $ settings that replace the defaults after the fields above are applied (e.g. the
    /// rig's $20-$27 from controller_settings(): $23 sets each axis' homing direction).
    std::map<int, double> settings;
};

/// The board `controller` of a rig: its axes with the rig's steps, rates, accelerations and
/// travel (max - min), so that a driver for that rig finds matching settings. `letters`, if
/// not empty, limits or extends the board to those axis letters (`--axes XYZA`). Throws
/// InputError for an unknown controller.
GrblSimulatorOptions simulator_for_rig(const RigModel& rig, const std::string& controller,
                                       const std::string& letters = "");

/// A change of an output, for tests and logs: "flood", "mist" or "aux<N>".
struct SimulatedOutputEvent {
    double time_s = 0;  ///< seconds since the simulator started (wall clock, not scaled)
    std::string output;
    bool on = false;
};

class GrblSimulator {
  public:
    /// Opens the pty/TCP endpoints and starts the controller thread. Throws btf::Error.
    explicit GrblSimulator(GrblSimulatorOptions options);
    ~GrblSimulator();  ///< stops the thread, closes the endpoints, removes the pty link
    GrblSimulator(const GrblSimulator&) = delete;
    GrblSimulator& operator=(const GrblSimulator&) = delete;

    /// The address a driver connects to: the pty link (or slave path) if a pty is served,
    /// else "tcp:127.0.0.1:PORT". After a dropped connection the pty is a new one.
    std::string address() const;
    std::string pty_path() const;
    std::string tcp_address() const;
    int tcp_port() const;

    // Observations (thread-safe snapshots).
    std::vector<SimulatedOutputEvent> output_events() const;
    std::vector<double> machine_position() const;  ///< board axis order (X Y Z A ...)
    GrblState state() const;
    long lines_received() const;
    int connections_dropped() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace btf
