// Test helpers shared by the GRBL tests: an arm4-like board (simulator axes and the matching
// controller axes) and a time scale that keeps the suite fast.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

#include "rig/grbl_controller.h"
#include "rig/grbl_simulator.h"
#include "rig/rig_driver.h"

namespace btf::test {

constexpr double kTimeScale = 10;
/// Per move: link round trips and thread wake-ups (pty/TCP, a loaded shared machine) on top
/// of the modelled motion time.
constexpr double kLinkSlack_s = 0.05;

/// The built-in arm4 rig's board "main" (homing toward every axis' minimum, soft limits on),
/// sped up, with power-up offsets the homing cycle has to travel.
inline GrblSimulatorOptions arm4_board(bool pty = true, bool tcp = false) {
    GrblSimulatorOptions o = simulator_for_rig(load_rig("arm4"), "main");
    const double start[] = {5, 3, 4, 2};
    for (size_t i = 0; i < o.axes.size() && i < 4; ++i) o.axes[i].start_offset_deg = start[i];
    o.time_scale = kTimeScale;
    o.pty = pty;
    o.tcp = tcp;
    return o;
}

/// The driver's configuration for arm4's board "main" at `address`, with short timeouts.
inline GrblControllerConfig arm4_controller(const std::string& address) {
    RigDriverOptions ro;
    ro.addresses["main"] = address;
    GrblControllerConfig c = controller_configs(load_rig("arm4"), ro).at(0);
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
