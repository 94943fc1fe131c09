// A virtual GRBL 1.1 or grblHAL motion controller that speaks the line protocol on a
// pseudo-terminal and/or a loopback TCP port, as faithful to the firmware as the rig's driver
// needs: banners on reset (and on open for an Arduino-style board), $$ settings stored with
// the firmware's validation, $# $G $I per flavour, G0/G1/G4/G53/G90/G91/G20/G21, M3-M9, $H
// homing in cycles against simulated switches, soft limits with their critical alarm, $J=
// jogging and jog cancel, $X, real-time ? ! ~ 0x18 and a pendant's feed hold, cycle start and
// safety door, status reports with the flavour's fields and refresh counters, alarms,
// coolant and aux outputs, with motion timed by rig/motion.h's coordinated model (sped up by a
// time scale) and injectable faults. Runs on its own thread; usable in-process from tests and
// as `btf rig simulate`. This facade composes the pieces: the endpoints
// (grbl_sim_endpoints.h), the settings (grbl_sim_settings.h), the machine
// (grbl_sim_machine.h), the interpreter (grbl_sim_interpreter.h, with grbl_sim_gcode.h) and
// the fault schedule (grbl_fault.h).
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "rig/grbl_fault.h"
#include "rig/grbl_protocol.h"
#include "rig/rig_model.h"

namespace btf {

/// Which firmware the simulated board is. Every behaviour in which GRBL 1.1h and grblHAL
/// differ follows it: banner and $I, the settings and their validation, the status report
/// fields, the error latch, what a reset or a new connection does, homing cycles, answering
/// `?` while homing or locked after a limit alarm, and the accepted M-codes.
enum class GrblFlavor {
    Grbl11,   ///< gnea/grbl 1.1h on an Arduino: resets when its port opens, 128-byte buffer
    GrblHal,  ///< grblHAL: error latch, $44.. homing cycles, 1024-byte buffer, no reset on connect
};

/// "grbl" or "grblhal", as `btf rig simulate --flavor` spells it.
std::string_view grbl_flavor_name(GrblFlavor flavor);
/// Parses "grbl" or "grblhal". Throws InputError("--flavor").
GrblFlavor parse_grbl_flavor(std::string_view text);

/// One simulated axis, in degrees (GRBL's "mm" are the rig's degrees).
struct SimulatedAxis {
    char letter = 'X';
    double steps_per_deg = 80;           ///< $100..
    double max_rate_deg_per_min = 3600;  ///< $110..
    double accel_deg_per_s2 = 90;        ///< $120..
    double travel_deg = 720;             ///< $130..
    /// Where the axis really sits at power-up, measured from its home switch into its travel
    /// (what homing has to travel to find the switch).
    double start_offset_deg = 5;
};

struct GrblSimulatorOptions {
    GrblFlavor flavor = GrblFlavor::GrblHal;
    /// The board's axes; any letters of X Y Z A B C. Settings are numbered by GRBL's fixed
    /// order ($100 X, $101 Y, $102 Z, $103 A, ...); missing lower letters get defaults. (GRBL
    /// 1.1h itself has X Y Z only; more letters simulate a grbl-Mega-5X-like build.)
    std::vector<SimulatedAxis> axes;
    double time_scale = 1;  ///< motion, dwell and homing run this many times faster
    /// $22: GRBL 1.1 $22=1 (power-up locked in Alarm until $H or $X); grblHAL $22=69 (enable,
    /// "homing on startup required" and "override locks": the same lock, $X unlocks). Set
    /// `settings[22]` for other grblHAL bits (e.g. 5: $X refused with error:46 until homed).
    bool homing_enabled = true;
    double homing_seek_deg_per_min = 1800;  ///< $25
    double homing_pulloff_deg = 1;          ///< $27
    /// grblHAL's homing cycles $44, $45, ... (an axis mask each, run in order); empty:
    /// grblHAL's defaults ($44=4 Z, $45=3 XY, the others 0). GRBL 1.1 ignores it: its cycles
    /// are compiled in (Z, then X and Y, then any other axis) and home every axis.
    std::vector<unsigned> homing_cycles;
    int rx_buffer_bytes = 0;   ///< receive buffer; 0: the flavour's (GRBL 128, grblHAL 1024)
    int planner_blocks = 0;    ///< usable planner blocks; 0: the flavour's (GRBL 15, grblHAL 100)
    bool report_wpos = false;  ///< $10 bit 0 clear: WPos instead of MPos
    std::vector<double> work_offset;  ///< G54 offset per axis (for WPos/G90 without G53)
    /// A new client (the pty opened, a TCP connection) resets the board like an Arduino's DTR
    /// line: power-up state, banner, position zero. Default: GRBL 1.1 yes, grblHAL no (it
    /// answers a connect with silence; the driver wakes it with a blank line or $I).
    std::optional<bool> reset_on_connect;
    bool pty = true;       ///< serve a pseudo-terminal
    std::string pty_link;  ///< optional symlink to the pty slave
    bool tcp = false;      ///< serve TCP on 127.0.0.1
    int tcp_port = 0;      ///< 0: any free port
    std::vector<GrblFault> faults;
    /// $ settings that replace the defaults after the fields above are applied (e.g. the
    /// rig's $20-$27 from controller_settings(): $23 sets each axis' homing direction). A
    /// number the flavour does not have is an InputError.
    std::map<int, double> settings;
};

/// The board `controller` of a rig, configured as `btf rig configure` would leave it: its
/// axes with the rig's steps, rates, accelerations and travel (max - min), the rig's homing
/// and limit settings, and (for grblHAL) homing cycles that cover every axis ($44=Z, $45=XY,
/// the other axes in $46). `letters`, if not empty, limits or extends the board to those axis
/// letters (`--axes XYZA`). Throws InputError for an unknown controller.
GrblSimulatorOptions simulator_for_rig(const RigModel& rig, const std::string& controller,
                                       const std::string& letters = "");

/// A change of an output, for tests and logs: "flood", "mist", "spindle" or "aux<N>".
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

    // The machine's own buttons, as a pendant or the control panel would press them; each
    // acts exactly as its real-time byte does (thread-safe, from any thread).
    void press_feed_hold();    ///< '!'
    void press_cycle_start();  ///< '~'
    /// The safety-door switch: opening it stops the motion (Door state) and locks $H/$X out
    /// (error:13); `~` resumes once it is closed again.
    void set_safety_door(bool open);
    /// Power off and on: the board forgets its position (0 at power-up), its G-code state and
    /// any alarm, keeps its $ settings (EEPROM), and prints its banner to the connected client.
    void power_cycle();

    // Observations (thread-safe snapshots).
    std::vector<SimulatedOutputEvent> output_events() const;
    std::vector<double> machine_position() const;  ///< board axis order (X Y Z A ...)
    GrblState state() const;
    std::map<int, double> settings() const;  ///< the stored $ settings, as `$$` reports them
    long lines_received() const;
    int connections_dropped() const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace btf
