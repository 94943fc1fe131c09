// CaptureRig: what the capture runner needs from a motion rig (home, move and wait, trigger,
// reconnect), so the runner is the same for GRBL boards on serial/pty/TCP and for tests.
// The GRBL implementation adapts rig/rig_driver.h (acquisition/grbl_capture_rig.h).
#pragma once

#include <functional>
#include <string>

#include "core/error.h"
#include "rig/kinematics.h"

namespace btf {

/// A rig problem, explained in words. `reconnect_safe`: the runner may reconnect, re-home and
/// retry the move (a dropped link, a reset, a recoverable alarm); otherwise it stops.
class RigFault : public Error {
  public:
    /// `kind` Input: the fault is the rig file's or an option's (a port that does not exist).
    RigFault(const std::string& message, bool reconnect_safe, ErrorKind kind = ErrorKind::Runtime)
        : Error(message, kind), reconnect_safe_(reconnect_safe) {}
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
    /// Before the first sample: connects, and homes unless the positions are trusted already
    /// (the boards report themselves homed since power-up, or --trust-position). True when
    /// it homed.
    virtual bool home_unless_trusted() {
        home();
        return true;
    }
    /// Moves every axis to its target, waits until motion has finished, and returns the
    /// positions the controller reports. Throws RigFault.
    virtual AxisPositions move_to(const AxisPositions& targets) = 0;
    /// Fires the camera trigger output (a pulse); does nothing on a rig without one.
    virtual void trigger() = 0;
    /// Drops the connection and opens it again (positions are untrusted until home()).
    virtual void reconnect() = 0;
    /// How the operator is heard during motion: `abandon` true stops the motion at once
    /// (safely, then a RigFault that needs a person); `say` reports a hold from the machine;
    /// `resume` is asked during such a hold whether to send cycle start. Optional.
    virtual void supervise(std::function<bool()> abandon,
                           std::function<void(const std::string&)> say,
                           std::function<bool()> resume) {
        (void)abandon, (void)say, (void)resume;
    }
};

}  // namespace btf
