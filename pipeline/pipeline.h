// `btf pipeline`: the whole chain on one surface with no hardware — plan the schedule on
// the rig, capture it through the simulated GRBL board on a real pty with the simulated
// camera (or render-only), fit the TensorTexture, evaluate it on the captured set and on
// held-out directions rendered fresh against the baselines, synthesize an orbit animation,
// and write DIR/report.html.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/sampling.h"
#include "pipeline/report.h"

namespace btf {

struct PipelineOptions {
    std::string surface = "coins";
    std::string sampling = "tensortextures-777";  ///< preset or ring-list YAML file
    std::string rig = "arm4";                     ///< built-in name or rig YAML file
    int size = 256, spp = 4;
    std::filesystem::path out = "out/pipeline";
    bool no_rig = false;    ///< render the captures directly instead of driving the rig
    double time_scale = 0;  ///< simulated board speed-up; 0: so the motion takes ~motion_target_s
    double motion_target_s = 30;
    uint64_t seed = 1;
    /// Rank choice of the reported model: "auto" (cross-validation, as `btf fit --ranks
    /// auto`: the smallest storage within auto_margin dB of the best held-out PSNR over
    /// default_candidates, one fold of every 4th sample of each ring, every 4th
    /// texel of a 256² capture) or "energy" (the fraction `energy` of each mode's energy kept;
    /// lower than `btf fit`'s 0.999, which keeps every rank of the default coins set).
    std::string ranks = "auto";
    double auto_margin = 0.25;
    double energy = 0.95;
    int frames = 36;   ///< orbit animation frames
    int examples = 4;  ///< held-out pairs shown as images
    /// Rank-sweep points besides the chosen ranks (each one fit and two evaluations, the
    /// costliest part of the run: the PCA baseline decomposes the image ensemble each time).
    int sweep_points = 3;
    /// Cap on the completion loop's fits for the excluded pairs; the report gives the change
    /// reached. The few excluded pairs barely move the basis after the first fits.
    int completion_fits = 20;
    bool quiet = false;
};

/// Runs every stage into options.out (its pipeline subfolders are replaced) and writes the
/// report. Progress on stderr unless quiet. Throws InputError naming the field for bad
/// options (held-out directions: heldout_sampling, core/sampling.h).
PipelineReport run_pipeline(const PipelineOptions& options);

}  // namespace btf
