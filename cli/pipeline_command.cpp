// btf pipeline: the whole chain on the built-in defaults (cli/pipeline.h) and the report.
#include <fmt/format.h>

#include <memory>

#include "cli/commands.h"
#include "pipeline/perspective_pipeline.h"
#include "pipeline/pipeline.h"

namespace btf::cli {

void setup_pipeline(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<PipelineOptions>();
    auto camera = std::make_shared<std::string>("ideal");
    auto camera_model = std::make_shared<std::string>("default");
    CLI::App* cmd = app.add_subcommand(
        "pipeline",
        "Plan, capture (simulated GRBL rig on a pty + simulated camera), fit, evaluate, "
        "synthesize and write an HTML report; needs no hardware and no files");
    cmd->add_option("--surface", o->surface,
                    "Simulated surface spec (coins, coins:seed=7, corn, ...)")
        ->capture_default_str();
    cmd->add_option("--sampling", o->sampling,
                    "Sampling preset (tensortextures-777, bonn-81) or ring-list YAML file")
        ->capture_default_str();
    cmd->add_option("--rig", o->rig, "Rig model: built-in name (arm4) or rig YAML file")
        ->capture_default_str();
    cmd->add_option("--size", o->size, "Capture width in texels")->capture_default_str();
    cmd->add_option("--spp", o->spp, "Simulated camera: samples per texel")->capture_default_str();
    cmd->add_option("-o,--out", o->out, "Output folder (schedule, dataset, model, report.html)")
        ->capture_default_str();
    cmd->add_flag(
        "--no-rig", o->no_rig,
        "Render the captures directly (in parallel) instead of driving the simulated rig");
    cmd->add_option("--time-scale", o->time_scale,
                    "Run the simulated board K times faster than real time (0: automatic, so "
                    "that the motion takes about 30 s)")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--seed", o->seed, "Seed of the planner and the simulated captures")
        ->capture_default_str();
    cmd->add_option(
           "--ranks", o->ranks,
           "Rank choice of the reported model: auto (cross-validation on the captures, "
           "as btf fit --ranks auto: smallest storage within --auto-margin dB of the "
           "best held-out PSNR at the full sampling's spacing) or energy (--energy of each "
           "mode's energy kept)")
        ->capture_default_str()
        ->check(CLI::IsMember({"auto", "energy"}));
    cmd->add_option("--auto-margin", o->auto_margin,
                    "With --ranks auto: held-out PSNR margin in dB")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 100.0));
    cmd->add_option("--energy", o->energy,
                    "With --ranks energy: fraction of each mode's energy the reported model "
                    "keeps")
        ->capture_default_str()
        ->check(CLI::Range(0.0, 1.0));
    cmd->add_option("--frames", o->frames, "Frames of the orbit animation")->capture_default_str();
    cmd->add_option("--sweep", o->sweep_points,
                    "Rank-sweep points for the error-vs-rank and error-vs-storage plots "
                    "(each costs a fit and two evaluations)")
        ->capture_default_str();
    cmd->add_option("--completion-fits", o->completion_fits,
                    "Most fit/refill rounds that fill the excluded pairs")
        ->capture_default_str();
    cmd->add_option(
           "--camera", *camera,
           "ideal: rectified simulated captures; perspective: calibrate on simulated "
           "ChArUco boards, capture with the simulated real camera, rectify/HDR/normalise, "
           "fit, and compare with ideal captures (report.html gets a camera-path section)")
        ->check(CLI::IsMember({"ideal", "perspective"}))
        ->capture_default_str();
    cmd->add_option(
           "--camera-model", *camera_model,
           "--camera perspective: the simulated camera (camera.yaml or default, default-srgb)")
        ->capture_default_str();
    cmd->callback([o, camera, camera_model, &g] {
        if (*camera == "perspective") {
            PerspectivePipelineOptions po;
            po.surface = o->surface;
            po.sampling = o->sampling;
            po.camera_model = *camera_model;
            po.size = o->size;
            po.spp = o->spp;
            po.out = o->out;
            po.seed = o->seed;
            po.energy = o->energy;
            po.quiet = g.quiet;
            PerspectivePipelineReport r = run_perspective_pipeline(po);
            fmt::print(
                "calibration RMS {:.3f} px; {} captured, {} missing; view error max {:.3f} deg; "
                "held-out PSNR ideal {:.2f} dB, perspective {:.2f} dB\n",
                r.calibration_rms_px, r.captured, r.missing, r.max_view_error_deg,
                r.ideal_heldout_psnr, r.perspective_heldout_psnr);
            fmt::print("report: {}\n", r.report.string());
            return;
        }
        PipelineOptions opts = *o;
        opts.quiet = g.quiet;
        run_pipeline(opts);
        fmt::print("report: {}\n", (opts.out / "report.html").string());
    });
}

}  // namespace btf::cli
