// GrblCaptureRig: the capture runner's CaptureRig on GRBL boards (rig/rig_driver.h), turning
// the controller layer's errors, whichever exchange they come from (homing, settings, moves,
// the camera trigger), into RigFaults that say what recovery is safe: a lost, silent or
// garbled link, a reset, lost steps or an alarm that only cost the position are reconnected
// and re-homed; a rejected line is retried once after a reconnect; a hard or soft limit, a
// homing cycle failed at the switches, mismatched settings or the operator's stop need a
// person.
#pragma once

#include <string>

#include "acquisition/capture_rig.h"
#include "rig/rig_driver.h"

namespace btf {

class GrblCaptureRig : public CaptureRig {
  public:
    GrblCaptureRig(RigModel rig, RigDriverOptions options = {});
    std::string description() const override;
    /// Connects (first time or after a reconnect) and homes every board.
    void home() override;
    bool home_unless_trusted() override;
    AxisPositions move_to(const AxisPositions& targets) override;
    void trigger() override;
    void reconnect() override;
    void supervise(std::function<bool()> abandon, std::function<void(const std::string&)> say,
                   std::function<bool()> resume) override;

    RigDriver& driver() { return driver_; }

  private:
    template <class F>
    auto guarded(const char* doing, F&& f) -> decltype(f());
    RigDriver driver_;
    std::function<bool()> abandon_;
};

/// Whether an ALARM:N leaves the rig safe to reconnect, re-home and go on without a person.
bool alarm_allows_reconnect(int code);

}  // namespace btf
