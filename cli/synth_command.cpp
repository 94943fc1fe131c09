// btf synth: images of a TensorTexture model for any view and light, or an orbit of frames.
#include <fmt/format.h>

#include <memory>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/error.h"
#include "core/progress.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct SynthOptions {
    std::string model, view, light, output, orbit = "view", interpolation = "auto";
    int frames = 0;
};

void run_synth(const SynthOptions& o, const GlobalOptions& g) {
    const Direction view = parse_direction("--view", o.view);
    const Direction light = parse_direction("--light", o.light);
    const TensorTexture model = read_ttex(o.model);
    const Synthesizer synth(model, parse_interpolation_scheme(o.interpolation, "--interpolation"));
    if (o.frames == 0) {
        const Image image = synth.render(view, light);
        write_image(o.output, image,
                    {{"btf:view_theta_deg", view.theta_deg().value},
                     {"btf:view_phi_deg", view.phi_deg().value},
                     {"btf:light_theta_deg", light.theta_deg().value},
                     {"btf:light_phi_deg", light.phi_deg().value}});
        fmt::print("wrote {} (view {}, light {})\n", o.output, view.to_string(), light.to_string());
        return;
    }
    if (o.orbit != "view" && o.orbit != "light" && o.orbit != "both")
        throw InputError("--orbit", fmt::format("'{}' is not view, light or both", o.orbit));
    const auto path = orbit_path(view, light, o.frames, o.orbit != "light", o.orbit != "view");
    ProgressBar progress("synthesising", path.size(), g.quiet);
    const auto files = render_path(synth, path, o.output, [&] { progress.advance(); });
    progress.finish();
    fmt::print("wrote {} frames: {} ... {}\n", files.size(), files.front().string(),
               files.back().string());
}

}  // namespace

void setup_synth(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<SynthOptions>();
    CLI::App* cmd = app.add_subcommand(
        "synth", "Synthesise images from a TensorTexture model for any view and light");
    cmd->add_option("--model", o->model, "Model file (.ttex)")->required();
    cmd->add_option("--view", o->view, "View direction THETA,PHI in degrees")->required();
    cmd->add_option("--light", o->light, "Light direction THETA,PHI in degrees")->required();
    cmd->add_option("-o,--out,--output", o->output,
                    "Image to write (.exr); with --frames a pattern, '####' the frame number")
        ->required();
    cmd->add_option("--frames", o->frames,
                    "Write an orbit of this many frames (360 degrees of azimuth)")
        ->check(CLI::PositiveNumber);
    cmd->add_option("--orbit", o->orbit, "What the orbit moves: view, light or both")
        ->capture_default_str();
    cmd->add_option("--interpolation", o->interpolation, btf::kInterpolationHelp)
        ->capture_default_str();
    cmd->callback([o, &g] { run_synth(*o, g); });
}

}  // namespace btf::cli
