// The options every command that talks to the rig's controllers shares (`btf rig ...` and
// `btf capture`): controller address overrides, the settings check, position trust, the
// streaming mode and the link's timing, parsed into the rig driver's options.
#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "rig/rig_driver.h"

namespace btf::cli {

struct RigLinkOptions {
    std::vector<std::string> controllers;  ///< NAME=ADDRESS
    bool ignore_settings = false, trust_position = false, char_counting = false;
    double reply_timeout_s = 5, connect_wait_s = 1.5;
};

/// Adds --controller, --ignore-settings, --trust-position, --char-counting, --reply-timeout
/// and --connect-wait to `cmd`.
void add_rig_link_options(CLI::App* cmd, RigLinkOptions& o);

/// The driver options these stand for; InputError naming the option for a bad value.
RigDriverOptions rig_driver_options(const RigLinkOptions& o);

}  // namespace btf::cli
