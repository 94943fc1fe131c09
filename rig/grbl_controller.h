// One GRBL 1.1 / grblHAL motion controller driven over a Transport: connect (flush, banner or
// wake-up, $I, $$ checked against the rig), home, unlock, coordinated moves in the rig's
// degrees (G90 G53 G0), waiting for motion (G4 P0 then an Idle status, under a watchdog),
// actual positions, feed hold / resume / soft reset and the camera trigger. A small state
// machine, Disconnected → Init → Idle/Alarm → Run → Hold, that distrusts positions after a
// connect, a reset or a position-losing alarm until the axes are homed again.
#pragma once

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rig/controller_settings.h"
#include "rig/grbl_protocol.h"
#include "rig/grbl_streamer.h"
#include "rig/rig_model.h"
#include "rig/transport.h"

namespace btf {

enum class ControllerState { Disconnected, Init, Idle, Alarm, Run, Hold };
std::string_view controller_state_name(ControllerState);

/// One rig axis as this controller sees it (degrees are GRBL's "mm").
struct ControllerAxis {
    std::string name;  ///< rig axis name, for messages
    char letter = 'X';
    double steps_per_deg = 0, max_rate_deg_per_min = 0, accel_deg_per_s2 = 0;
    double min_deg = 0, max_deg = 0;  ///< rig limits; travel ($13x) is max - min
    double home_deg = 0;              ///< where the home switch is (min, max or between)
    /// The rig's axis, for machine_mapping().
    AxisSpec spec() const {
        AxisSpec s;
        s.min_deg = min_deg, s.max_deg = max_deg, s.home_deg = home_deg, s.letter = letter;
        s.max_rate_deg_per_min = max_rate_deg_per_min, s.accel_deg_per_s2 = accel_deg_per_s2;
        s.steps_per_deg = steps_per_deg;
        return s;
    }
};

/// How long a controller is waited for, and how often it is asked for its status.
struct ControllerTiming {
    std::chrono::milliseconds banner_wait{1500};  ///< an Arduino resets when the port opens
    std::chrono::milliseconds reply_timeout{5000};
    std::chrono::milliseconds poll{100};       ///< status polling while waiting for motion
    std::chrono::milliseconds watchdog{3000};  ///< silence that counts as a dead controller
    double homing_timeout_s = 180;
    /// A move may take its expected time (from the board's own $110/$120) × factor + extra
    /// before it counts as stuck.
    double motion_timeout_factor = 1.5, motion_timeout_extra_s = 10;
};

/// The operator's side of a motion: whether to stop now (Ctrl-C twice), what to say when the
/// machine holds by itself (a pendant's feed hold or a safety door), and whether to send cycle
/// start. Every hook is optional.
struct OperatorHooks {
    std::function<bool()> abort;                  ///< true: stop the motion now (hold + reset)
    std::function<void(const std::string&)> say;  ///< messages while held
    std::function<bool()> resume;                 ///< polled while held: true sends cycle start
};

struct GrblControllerConfig {
    std::string name = "main";
    std::string address;
    int baud = 115200;
    std::vector<ControllerAxis> axes;
    /// The $ settings the rig implies (controller_settings()): checked on connect.
    std::vector<ExpectedSetting> expected_settings;
    TriggerKind trigger = TriggerKind::None;
    int trigger_pin = 0;
    double trigger_pulse_s = 0.05;
    StreamMode mode = StreamMode::SendAndWait;
    bool ignore_settings_mismatch = false;
    double settings_tolerance = 1e-3;  ///< relative
    /// Accept the controller's position without homing (e.g. homed earlier by `btf rig home`).
    bool trust_position = false;
    ControllerTiming timing;
    double position_tolerance_deg = 0.005;
};

class GrblController {
  public:
    explicit GrblController(GrblControllerConfig config);
    ~GrblController();

    /// Opens the link and brings the controller to Idle or Alarm. Refuses (btf::Error) when
    /// the settings differ from the rig, unless ignore_settings_mismatch.
    void connect();
    void disconnect();

    ControllerState state() const { return state_; }
    bool positions_trusted() const { return trusted_; }
    /// How the board homes, from its settings (valid after connect).
    const HomingSetup& homing() const { return homing_; }
    const GrblControllerConfig& config() const { return config_; }
    const std::optional<GrblBanner>& banner() const { return banner_; }
    const std::string& version_info() const { return version_; }
    int rx_buffer_bytes() const { return rx_buffer_bytes_; }
    const std::map<int, std::string>& settings() const { return settings_; }
    std::vector<SettingMismatch> check_settings() const;

    /// $H and wait (watched) for the cycle; positions are trusted afterwards.
    void home();
    /// $X: leaves Alarm without homing; positions stay untrusted.
    void unlock();
    /// Queues a rapid coordinated move of the given axes (letter → rig degrees).
    void start_move(const std::map<char, double>& targets_deg);
    /// Waits until the queued motion is done (G4 P0, then an Idle status), at most the
    /// expected time (the longer of `expected_s` and the board's own estimate from its
    /// $110/$120) × factor + extra, with the watchdog; then checks the reached position.
    void wait_motion(double expected_s = 0);
    /// Fresh status report (also refreshes the position).
    GrblStatus query_status();
    /// Actual rig angles of this controller's axes (letter → degrees), from a fresh status.
    std::map<char, double> position();
    void feed_hold();
    void resume();
    /// Stops all motion now, the safe way: feed hold (decelerates without losing steps),
    /// a wait for it to come to rest, then a soft reset (empties the planner). Positions are
    /// untrusted afterwards. Never throws; says what it did ("feed hold and soft reset
    /// sent; stopped at ...").
    std::string halt() noexcept;
    void set_operator(OperatorHooks hooks) { operator_ = std::move(hooks); }

    // --- operator commands (btf rig unlock|jog|console|configure) ---------------------------
    /// The last ALARM:N heard since connect (0: none) and the last [MSG:...] text.
    int last_alarm() const { return last_alarm_; }
    const std::string& last_message() const;
    /// Jogs one axis to `target_deg` (rig degrees) at `feed_deg_per_min` with $J= in machine
    /// coordinates, and waits until the jog ends. Refuses targets outside the rig's range and
    /// untrusted positions, like a move.
    void jog(char letter, double target_deg, double feed_deg_per_min);
    /// Sends one line as typed and waits for its reply (GrblCommandError on error:N).
    GrblReply send_line(const std::string& line);
    /// Sends a real-time byte (? ! ~ 0x18 0x85).
    void send_realtime(char c);
    /// Reads what the controller says for up to `wait` (alarms included), line by line.
    void listen(std::chrono::milliseconds wait, const std::function<void(const GrblLine&)>& sink);
    /// Writes "$N=value" lines one by one, then reads the settings back.
    void write_settings(const std::vector<std::string>& lines);
    /// 0x18: stops at once; waits for the banner; positions are no longer trusted.
    void soft_reset();
    /// Fires the camera trigger once (and waits for the pulse to end).
    void trigger();

  private:
    template <class F>
    auto guarded(F&& f) -> decltype(f());
    void require_link() const;
    void require_motion_allowed() const;
    // The steps of connect().
    void open_link();
    void wake_up();
    /// Reads until a banner arrives (alarms before it are expected); false after `wait`.
    bool pump_banner(std::chrono::milliseconds wait);
    bool answers_blank_line();
    void read_build_info();
    void read_settings();
    void refuse_mismatched_settings();
    void update_from_status(const GrblStatus& s);
    std::vector<double> machine_position(const GrblStatus& s) const;
    const ControllerAxis& axis(char letter) const;
    const MachineMapping& mapping(const ControllerAxis& a) const;
    void update_mappings();
    /// grblHAL with $10 bit 12 answers status requests during a homing cycle; GRBL 1.1 and
    /// grblHAL without it fall silent until the cycle ends.
    bool answers_status_while_homing() const;
    /// Whether $H homes every axis of this board (grblHAL: its cycles $44..$49 cover them).
    bool homing_covers_axes() const;
    /// grblHAL: whether $# reports every axis of this board homed ([HOME:...:mask]).
    bool all_axes_homed();
    /// The move's time on this board's own $110/$120, from the last known position.
    double own_move_time(const std::map<char, double>& machine_targets) const;
    /// The machine is in a hold nobody here asked for: waits until it runs again (cycle start
    /// on the machine, or from the operator hook), stops on the abort hook.
    void wait_out_hold(const GrblStatus& held);
    [[noreturn]] void stop_for_operator();
    /// The operator's stop during a jog: jog cancel, then at rest (halt if it is not).
    [[noreturn]] void cancel_jog_for_operator();
    /// 0x18, then the banner (false: none within the reply timeout).
    bool reset_and_await_banner();
    /// After a reset: positions untrusted, no motion queued.
    void forget_motion();

    GrblControllerConfig config_;
    std::unique_ptr<Transport> transport_;
    std::unique_ptr<GrblStreamer> streamer_;
    ControllerState state_ = ControllerState::Disconnected;
    bool trusted_ = false;
    std::optional<GrblBanner> banner_;
    std::string version_;
    std::string firmware_;  ///< $I's [FIRMWARE:...] ("Grbl" when it has none)
    int rx_buffer_bytes_ = 128;
    std::map<int, std::string> settings_;
    std::vector<double> wco_, machine_;
    std::map<char, double> targets_;  ///< machine coordinates of the last move
    double expected_s_ = 0;           ///< own estimate of the queued motion
    HomingSetup homing_;
    OperatorHooks operator_;
    bool hold_requested_ = false;
    bool ever_opened_ = false;
    int last_alarm_ = 0;
    std::function<void(const GrblLine&)>
        sink_;  ///< listen()'s, while it runs  ///< the link opened once: a later open failure may
                ///< be passing  ///< feed_hold() was called: a Hold is ours
    std::map<char, MachineMapping> mappings_;
};

}  // namespace btf
