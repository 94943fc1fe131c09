// GrblCaptureRig: the capture runner's CaptureRig on GRBL boards (rig/grbl_rig.h), turning
// the controller layer's errors into RigFaults that say whether reconnecting is safe: a lost
// link, a reset or an alarm that only cost the position are; a hard limit, a soft limit or a
// failed homing cycle need a person at the rig.
#pragma once

#include <string>

#include "acquisition/capture_rig.h"
#include "rig/grbl_rig.h"

namespace btf {

class GrblCaptureRig : public CaptureRig {
  public:
    GrblCaptureRig(RigModel rig, GrblRigOptions options = {});
    std::string description() const override;
    /// Connects (first time or after a reconnect) and homes every board.
    void home() override;
    AxisPositions move_to(const AxisPositions& targets) override;
    void trigger() override;
    void reconnect() override;

    GrblRig& driver() { return driver_; }

  private:
    template <class F>
    auto guarded(const char* doing, F&& f) -> decltype(f());
    GrblRig driver_;
    std::string description_;
    bool connected_ = false;
};

/// Whether an ALARM:N leaves the rig safe to reconnect, re-home and go on without a person.
bool alarm_allows_reconnect(int code);

}  // namespace btf
