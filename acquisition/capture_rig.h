// CaptureRig: what the capture runner needs from a motion rig (home, move and wait, trigger,
// reconnect), so the runner is the same for GRBL boards on serial/pty/TCP and for tests.
// The GRBL implementation adapts rig/rig_driver.h (acquisition/grbl_capture_rig.h).
#pragma once

#include <functional>
#include <string>

#include "core/error.h"
#include "rig/kinematics.h"

namespace btf {

/// What the capture runner may do about a rig fault without a person at the rig.
enum class RigRecovery {
    /// Stop with the resume command: a limit switch, a failed homing cycle, mismatched
    /// settings, a bad rig file or port, the operator's own stop.
    Stop,
    /// Reconnect, home again and retry (with back-off): a lost, silent or garbled link, an
    /// unexpected reset, lost steps, an alarm that only cost the position.
    Reconnect,
    /// A line the controller rejected (error:N). A reconnect clears grblHAL's error latch and
    /// a line mangled by noise, so the exchange is retried once; rejected again, it stops.
    RetryOnce,
};

/// A rig problem, explained in words, and what may be done about it.
class RigFault : public Error {
  public:
    /// `kind` Input: the fault is the rig file's or an option's (a port that does not exist).
    RigFault(const std::string& message, RigRecovery recovery, ErrorKind kind = ErrorKind::Runtime)
        : Error(message, kind), recovery_(recovery) {}
    /// `reconnect_safe`: Reconnect, otherwise Stop.
    RigFault(const std::string& message, bool reconnect_safe, ErrorKind kind = ErrorKind::Runtime)
        : RigFault(message, reconnect_safe ? RigRecovery::Reconnect : RigRecovery::Stop, kind) {}
    RigRecovery recovery() const { return recovery_; }
    bool reconnect_safe() const { return recovery_ != RigRecovery::Stop; }

  private:
    RigRecovery recovery_;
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
