#include "cli/rig_link_options.h"

#include "cli/option_values.h"
#include "core/error.h"

namespace btf::cli {

void add_rig_link_options(CLI::App* cmd, RigLinkOptions& o) {
    cmd->add_option("--controller", o.controllers,
                    "Override a controller's address: NAME=ADDRESS (/dev/ttyUSB0, a pty, "
                    "tcp:HOST:PORT); repeatable")
        ->default_str("")
        ->allow_extra_args(false);  // one NAME=ADDRESS each: AXIS and DELTA are not taken
    cmd->add_flag("--ignore-settings", o.ignore_settings,
                  "Run although the controller's $$ settings differ from the rig file");
    cmd->add_flag("--trust-position", o.trust_position,
                  "Trust the controller's position without homing (homed earlier)");
    cmd->add_flag("--char-counting", o.char_counting,
                  "Stream by character counting against the receive buffer (default: "
                  "send-and-wait)");
    cmd->add_option("--reply-timeout", o.reply_timeout_s, "Seconds to wait for each reply")
        ->capture_default_str();
    cmd->add_option("--connect-wait", o.connect_wait_s,
                    "Seconds to wait for the banner of a board that resets when the port opens "
                    "(Arduino) before waking it with a blank line")
        ->capture_default_str();
}

RigDriverOptions rig_driver_options(const RigLinkOptions& o) {
    RigDriverOptions d;
    for (const auto& c : o.controllers) d.addresses.insert(parse_name_address("--controller", c));
    d.mode = o.char_counting ? StreamMode::CharacterCounting : StreamMode::SendAndWait;
    d.ignore_settings_mismatch = o.ignore_settings;
    d.trust_position = o.trust_position;
    check_range("--reply-timeout", o.reply_timeout_s, {0, true}, {3600});
    d.timing.reply_timeout = std::chrono::milliseconds(static_cast<long>(o.reply_timeout_s * 1000));
    check_range("--connect-wait", o.connect_wait_s, {0}, {600});
    d.timing.banner_wait = std::chrono::milliseconds(static_cast<long>(o.connect_wait_s * 1000));
    return d;
}

}  // namespace btf::cli
