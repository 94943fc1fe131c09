#include "acquisition/grbl_capture_rig.h"

#include <fmt/format.h>

#include "rig/grbl_streamer.h"

namespace btf {

bool alarm_allows_reconnect(int code) {
    // 1 hard limit, 2 soft limit (the target is outside the travel: it would repeat),
    // 7 door opened during homing, 8-9 homing failed at the switches: a person has to look.
    // 3 (reset in motion), 6 (reset during homing: the cycle was cut off, the switches are
    // fine), 4/5 (probe), 10+ (grblHAL: e-stop released, ...) only cost the position.
    return !(code == 1 || code == 2 || (code >= 7 && code <= 9));
}

GrblCaptureRig::GrblCaptureRig(RigModel rig, RigDriverOptions options)
    : driver_(std::move(rig), std::move(options)) {}

std::string GrblCaptureRig::description() const {
    return fmt::format("rig '{}': {}", driver_.rig().name, driver_.description());
}

template <class F>
auto GrblCaptureRig::guarded(const char* doing, F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const GrblAlarmError& e) {
        bool safe = alarm_allows_reconnect(e.code()) && !(abandon_ && abandon_());
        throw RigFault(fmt::format("{}: {}", doing, e.what()), safe);
    } catch (const GrblLinkError& e) {
        throw RigFault(fmt::format("{}: {}", doing, e.what()), !(abandon_ && abandon_()));
    } catch (const GrblCommandError& e) {
        // A rejected line moved nothing. It may be grblHAL's latched error or a line mangled
        // on the wire (a reconnect clears both); rejected again, the schedule or the board
        // needs a look.
        throw RigFault(fmt::format("{}: {}", doing, e.what()),
                       abandon_ && abandon_() ? RigRecovery::Stop : RigRecovery::RetryOnce);
    } catch (const RigFault&) {
        throw;
    } catch (const Error& e) {
        // Bad rig files, missing ports and mismatched controller settings do not mend by
        // reconnecting; a position check failure after a move (lost steps) does, by re-homing.
        // An operator's stop is final.
        bool safe = e.kind() != ErrorKind::Input && !(abandon_ && abandon_());
        throw RigFault(fmt::format("{}: {}", doing, e.what()), safe, e.kind());
    }
}

void GrblCaptureRig::home() {
    guarded("homing", [&] { driver_.home(); });  // connects and resets boards as needed
}

bool GrblCaptureRig::home_unless_trusted() {
    return guarded("homing", [&] {
        for (GrblController* c : driver_.controllers())
            if (c->state() == ControllerState::Disconnected) c->connect();
        if (driver_.positions_trusted()) return false;
        driver_.home();
        return true;
    });
}

AxisPositions GrblCaptureRig::move_to(const AxisPositions& targets) {
    return guarded("moving", [&] {
        driver_.move_to(targets);
        return driver_.position();
    });
}

void GrblCaptureRig::trigger() {
    guarded("triggering the camera", [&] { driver_.trigger(); });
}

void GrblCaptureRig::supervise(std::function<bool()> abandon,
                               std::function<void(const std::string&)> say,
                               std::function<bool()> resume) {
    abandon_ = abandon;
    driver_.set_operator({std::move(abandon), std::move(say), std::move(resume)});
}

void GrblCaptureRig::reconnect() {
    guarded("reconnecting", [&] { driver_.reconnect(); });
}

}  // namespace btf
