// CaptureRig: what the capture runner needs from a motion rig (home, move and wait, trigger,
// reconnect), so the runner is the same for GRBL boards on serial/pty/TCP and for tests.
// The GRBL implementation adapts rig/rig_driver.h (acquisition/grbl_capture_rig.h).
#pragma once

#include <string>

#include "core/error.h"
#include "rig/kinematics.h"

namespace btf {

/// A rig problem, explained in words. `reconnect_safe`: the runner may reconnect, re-home and
/// retry the move (a dropped link, a reset, a recoverable alarm); otherwise it stops.
class RigFault : public Error {
  public:
    RigFault(const std::string& message, bool reconnect_safe)
        : Error(message), reconnect_safe_(reconnect_safe) {}
    bool reconnect_safe() const { return reconnect_safe_; }

  private:
    bool reconnect_safe_;
};

class CaptureRig {
  public:
    virtual ~CaptureRig() = default;
    /// "GRBL at /dev/pts/3 (grblHAL 1.1f)", for logs.
    virtual std::string description() const = 0;
    /// Connects if needed, clears alarms and homes; positions are trusted only afterwards.
    virtual void home() = 0;
    /// Moves every axis to its target, waits until motion has finished, and returns the
    /// positions the controller reports. Throws RigFault.
    virtual AxisPositions move_to(const AxisPositions& targets) = 0;
    /// Fires the camera trigger output (a pulse); does nothing on a rig without one.
    virtual void trigger() = 0;
    /// Drops the connection and opens it again (positions are untrusted until home()).
    virtual void reconnect() = 0;
};

}  // namespace btf
