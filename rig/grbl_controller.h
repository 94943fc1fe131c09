// One GRBL 1.1 / grblHAL motion controller driven over a Transport: connect (flush, banner or
// wake-up, $I, $$ checked against the rig), home, unlock, coordinated moves in the rig's
// degrees (G90 G53 G0), waiting for motion (G4 P0 then an Idle status, under a watchdog),
// actual positions, feed hold / resume / soft reset and the camera trigger. A small state
// machine, Disconnected → Init → Idle/Alarm → Run → Hold, that distrusts positions after a
// connect, a reset or a position-losing alarm until the axes are homed again.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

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
    double home_deg = 0;              ///< the rig angle at machine zero (set by homing)
};

/// How long a controller is waited for, and how often it is asked for its status.
struct ControllerTiming {
    std::chrono::milliseconds banner_wait{1500};  ///< an Arduino resets when the port opens
    std::chrono::milliseconds reply_timeout{5000};
    std::chrono::milliseconds poll{100};       ///< status polling while waiting for motion
    std::chrono::milliseconds watchdog{3000};  ///< silence that counts as a dead controller
    double homing_timeout_s = 180;
    /// A move may take its expected time × factor + extra before it counts as stuck.
    double motion_timeout_factor = 1.5, motion_timeout_extra_s = 10;
};

struct GrblControllerConfig {
    std::string name = "main";
    std::string address;
    int baud = 115200;
    std::vector<ControllerAxis> axes;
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

/// A $ setting that disagrees with the rig file.
struct SettingMismatch {
    std::string axis;
    char letter = 'X';
    int setting = 0;
    std::string what;
    double rig = 0;
    std::optional<double> controller;  ///< nullopt: the controller does not report it
    std::string describe() const;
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
    /// Waits until the queued motion is done (G4 P0, then an Idle status), at most
    /// `expected_s` × factor + extra, with the watchdog; then checks the reached position.
    void wait_motion(double expected_s);
    /// Fresh status report (also refreshes the position).
    GrblStatus query_status();
    /// Actual rig angles of this controller's axes (letter → degrees), from a fresh status.
    std::map<char, double> position();
    void feed_hold();
    void resume();
    /// 0x18: stops at once; waits for the banner; positions are no longer trusted.
    void soft_reset();
    /// Fires the camera trigger once (and waits for the pulse to end).
    void trigger();

  private:
    template <class F>
    auto guarded(F&& f) -> decltype(f());
    void require_link() const;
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

    GrblControllerConfig config_;
    std::unique_ptr<Transport> transport_;
    std::unique_ptr<GrblStreamer> streamer_;
    ControllerState state_ = ControllerState::Disconnected;
    bool trusted_ = false;
    std::optional<GrblBanner> banner_;
    std::string version_;
    int rx_buffer_bytes_ = 128;
    std::map<int, std::string> settings_;
    std::vector<double> wco_, machine_;
    std::map<char, double> targets_;  ///< machine coordinates of the last move
};

}  // namespace btf
