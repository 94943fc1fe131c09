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
/// `btf render`: simulated captures (cli/render_command.cpp).
void setup_render(CLI::App& app, const GlobalOptions& g);
/// btf dataset info|verify|import|export (acquisition/).
void setup_dataset(CLI::App& app, const GlobalOptions& g);
/// btf capture (acquisition/).
void setup_capture(CLI::App& app, const GlobalOptions& g);

/// btf rig show|ports|status|home|goto|simulate (rig/: GRBL drivers and the simulated controller).
void setup_rig(CLI::App& app, const GlobalOptions& g);
/// btf fit | synth | basis | eval (fitting/).
void setup_fit(CLI::App& app, const GlobalOptions& g);
void setup_synth(CLI::App& app, const GlobalOptions& g);
void setup_basis(CLI::App& app, const GlobalOptions& g);
void setup_eval(CLI::App& app, const GlobalOptions& g);
/// btf pipeline: the whole chain and the HTML report (cli/pipeline.h).
void setup_pipeline(CLI::App& app, const GlobalOptions& g);
/// btf animate: a TensorTexture on a shape, ray traced (cli/animate.h).
void setup_animate(CLI::App& app, const GlobalOptions& g);
/// btf calibrate camera | render-board: camera calibration (acquisition/calibration.h).
void setup_calibrate(CLI::App& app, const GlobalOptions& g);

}  // namespace btf::cli
