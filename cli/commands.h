// The btf subcommands: one setup function each, binding options into a plain struct and
// calling into the libraries. No logic lives here beyond argument handling.
#pragma once

#include <CLI/CLI.hpp>

namespace btf::cli {

/// Options every subcommand sees.
struct GlobalOptions {
    bool quiet = false;
};

/// `btf plan`: schedule planning (rig/schedule.h).
void setup_plan(CLI::App& app, const GlobalOptions& g);


}  // namespace btf::cli
