// Test helpers shared by the GRBL tests: an arm4-like board (simulator axes and the matching
// controller axes) and a time scale that keeps the suite fast.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "rig/grbl_controller.h"
#include "rig/grbl_simulator.h"

namespace btf::test {

constexpr double kTimeScale = 10;
/// Per move: link round trips and thread wake-ups (pty/TCP, a loaded shared machine) on top
/// of the modelled motion time.
constexpr double kLinkSlack_s = 0.05;

inline GrblSimulatorOptions arm4_board(bool pty = true, bool tcp = false) {
    GrblSimulatorOptions o;
    o.axes = {{'X', 80, 3600, 90, 720, 5},
              {'Y', 80, 1200, 40, 80, 3},
              {'Z', 80, 2400, 60, 360, 4},
              {'A', 80, 1200, 40, 85, 2}};
    o.time_scale = kTimeScale;
    o.pty = pty;
    o.tcp = tcp;
    return o;
}

inline GrblControllerConfig arm4_controller(const std::string& address) {
    GrblControllerConfig c;
    c.name = "main";
    c.address = address;
    c.axes = {{"turntable", 'X', 80, 3600, 90, -360, 360, 0},
              {"camera_tilt", 'Y', 80, 1200, 40, 0, 80, 0},
              {"light_azimuth", 'Z', 80, 2400, 60, 0, 360, 0},
              {"light_tilt", 'A', 80, 1200, 40, 0, 85, 0}};
    c.timing.banner_wait = std::chrono::milliseconds(300);
    c.timing.reply_timeout = std::chrono::milliseconds(2000);
    c.timing.watchdog = std::chrono::milliseconds(1000);
    c.timing.poll = std::chrono::milliseconds(50);
    return c;
}

/// A unique path for a pty symlink in the temp folder.
inline std::string temp_link(const std::string& tag) {
    auto p =
        std::filesystem::temp_directory_path() / ("btf-" + tag + "-" + std::to_string(::getpid()));
    return p.string();
}

}  // namespace btf::test
