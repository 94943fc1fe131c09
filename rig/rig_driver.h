// A whole rig driven through its GRBL controllers: one GrblController per board named in the
// rig model, each axis sent to its board by letter. A move goes to every board whose axes
// change and waits for all of them; positions come back as AxisPositions.
//
// Errors, for callers that recover (the capture runner): GrblLinkError (hang-up, silence,
// unexpected reset) and GrblAlarmError are recoverable by reconnect() + home(); so is a
// position check failure after a move (btf::Error mentioning re-homing). GrblCommandError (a
// rejected line) and a settings mismatch are not: they need a person.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "rig/grbl_controller.h"
#include "rig/kinematics.h"
#include "rig/rig_model.h"

namespace btf {

struct RigDriverOptions {
    /// Controller addresses that replace the rig file's (`--controller NAME=ADDRESS`).
    std::map<std::string, std::string> addresses;
    StreamMode mode = StreamMode::SendAndWait;
    bool ignore_settings_mismatch = false;
    bool trust_position = false;
    /// Timeouts and polling of every controller.
    ControllerTiming timing;
};

/// The controller configurations for a rig: its axes grouped by board, addresses overridden.
/// Throws InputError for an override naming no controller of the rig.
std::vector<GrblControllerConfig> controller_configs(const RigModel& rig,
                                                     const RigDriverOptions& options);

class RigDriver {
  public:
    RigDriver(RigModel rig, RigDriverOptions options = {});

    void connect();
    void disconnect();
    /// Drops every link and connects again (positions are untrusted until home()).
    void reconnect();
    /// Connects boards that are not connected, resets those in Alarm (a hard-limit alarm
    /// ignores everything until a reset), then homes every board.
    void home();
    /// "main: grblHAL 1.1f at /dev/pts/3 (Idle); arm: ..." for logs.
    std::string description() const;
    /// Moves every axis to `target` (boards in parallel) and waits for all of them. When one
    /// board fails, the others are halted before the error propagates: nothing keeps moving.
    void move_to(const AxisPositions& target);
    /// Actual axis positions, read from the controllers.
    AxisPositions position();
    /// Fires the camera trigger on every board that has one.
    void trigger();
    void feed_hold();
    void resume();
    void soft_reset();
    /// Stops every board now (feed hold, then soft reset; see GrblController::halt) and says
    /// what each did. Never throws.
    std::string halt() noexcept;
    /// The operator hooks for every board's motions (abort, hold messages, cycle start).
    void set_operator(const OperatorHooks& hooks);
    bool positions_trusted() const;

    const RigModel& rig() const { return rig_; }
    std::vector<GrblController*> controllers();
    /// The board an axis is wired to.
    GrblController& controller_of(Axis axis);

  private:
    void halt_others(size_t failed) noexcept;
    RigModel rig_;
    std::vector<std::unique_ptr<GrblController>> controllers_;
    std::array<size_t, kAxisCount> board_of_{};
    std::optional<AxisPositions> known_;  ///< last commanded/read position
};

}  // namespace btf
