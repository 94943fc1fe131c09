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

/// btf fit | synth | basis | eval (fitting/).
void setup_fit(CLI::App& app, const GlobalOptions& g);
void setup_synth(CLI::App& app, const GlobalOptions& g);
void setup_basis(CLI::App& app, const GlobalOptions& g);
void setup_eval(CLI::App& app, const GlobalOptions& g);


}  // namespace btf::cli
