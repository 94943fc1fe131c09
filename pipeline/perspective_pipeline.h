// The real-camera path end to end on the simulated rig: render ChArUco board images and
// calibrate the camera from them, capture a sampling with the simulated perspective camera
// (processed with the calibrated model) and the same sampling ideally (orthographic
// renders), fit a TensorTexture to each, and score both on held-out ideal renders. Writes
// the pipeline's DIR/report.html (pipeline/report.h) with its camera-path section: a raw
// frame (detected markers drawn), a rectified capture beside its ideal render and their
// error, the measured-direction errors and the calibration residuals.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace btf {

struct PerspectivePipelineOptions {
    std::string surface = "corn:size=64";
    std::string sampling = "tensortextures-777";
    std::string camera_model = "default";  ///< the simulated (true) camera
    int size = 32, spp = 4;
    int calibration_views = 10;
    std::filesystem::path out = "out/perspective";
    uint64_t seed = 1;
    int view_rank = 0, light_rank = 0;  ///< 0: chosen by `energy`
    double energy = 0.95;
    bool quiet = false;
};

struct PerspectivePipelineReport {
    double calibration_rms_px = 0, focal_error_percent = 0;
    int captured = 0, missing = 0;
    std::vector<std::string> missing_reasons;
    double max_view_error_deg = 0, mean_view_error_deg = 0, max_light_error_deg = 0;
    double ideal_heldout_psnr = 0, perspective_heldout_psnr = 0;
    int view_rank = 0, light_rank = 0;
    std::filesystem::path report;
};

/// Runs every stage into options.out; throws InputError for bad options.
PerspectivePipelineReport run_perspective_pipeline(const PerspectivePipelineOptions& options);

}  // namespace btf
