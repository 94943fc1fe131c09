// btf: the btfkit command-line program (plan, render, rig, capture, fit, synth, ...).
#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>

#include "cli/commands.h"
#include "cli/unknown_command.h"
#include "core/error.h"

int main(int argc, char** argv) {
    CLI::App app{
        "btfkit: acquire bidirectional texture functions and learn TensorTextures.\n"
        "Run `btf <command> --help` for the options of each command."};
    app.name("btf");
    app.require_subcommand(1);
    app.fallthrough();
    app.set_version_flag("--version", "btf " BTF_VERSION, "Print the btfkit version and exit");
    // Every option's default shows in --help (subcommands inherit this).
    app.option_defaults()->always_capture_default();
    btf::cli::GlobalOptions global;
    app.add_flag("-q,--quiet", global.quiet, "No progress output on stderr");
    btf::cli::setup_plan(app, global);
    btf::cli::setup_render(app, global);
    btf::cli::setup_dataset(app, global);
    btf::cli::setup_capture(app, global);
    btf::cli::setup_rig(app, global);
    btf::cli::setup_fit(app, global);
    btf::cli::setup_synth(app, global);
    btf::cli::setup_basis(app, global);
    btf::cli::setup_eval(app, global);
    btf::cli::setup_pipeline(app, global);
    btf::cli::setup_animate(app, global);
    btf::cli::setup_calibrate(app, global);

    if (auto unknown = btf::cli::unknown_command_message(app, argc, argv)) {
        std::fprintf(stderr, "%s\n", unknown->c_str());
        return 2;
    }
    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        // Bad command-line input: one line, exit 2 like every other input error.
        std::fprintf(stderr, "btf: error: %s\n", e.what());
        return 2;
    } catch (const btf::Error& e) {
        std::fprintf(stderr, "btf: error: %s\n", e.what());
        return e.exit_code();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "btf: internal error: %s\n", e.what());
        return 1;
    }
    return 0;
}
