// The btf subcommands: one setup function each, binding options into a plain struct and
// calling into the libraries. No logic lives here beyond argument handling.
#pragma once

#include <CLI/CLI.hpp>

namespace btf::cli {

/// Options every subcommand sees.
struct GlobalOptions {
    bool quiet = false;
};

/// btf dataset info|verify|import|export (acquisition/).
void setup_dataset(CLI::App& app, const GlobalOptions& g);
/// btf capture (acquisition/).
void setup_capture(CLI::App& app, const GlobalOptions& g);


}  // namespace btf::cli
