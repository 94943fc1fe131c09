// The pipeline report: DIR/report.html, one self-contained page (no scripts, no network;
// images and SVG plots beside it, linked relatively) summarising a `btf pipeline` run — the
// schedule against the naive order, the captures, the basis, error tables and plots
// (TensorTexture against PCA at equal storage), held-out ground truth beside synthesis, the
// orbit animation, and for the real-camera path its calibration, rectification and measured
// directions.
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/direction.h"
#include "fitting/cross_validation.h"
#include "fitting/evaluation.h"

namespace btf {

/// One wall-clock stage of the run.
struct StageTime {
    std::string name;
    double seconds = 0;
};

/// One model of the rank sweep, scored on the captured set and on the held-out set.
struct RankPoint {
    int view_rank = 0, light_rank = 0;
    size_t stored_values = 0;
    int pca_components = 0;
    double captured_psnr = 0, heldout_psnr = 0;          ///< TensorTexture
    double pca_captured_psnr = 0, pca_heldout_psnr = 0;  ///< PCA at equal storage
    bool chosen = false;                                 ///< the model the report is about
};

/// A held-out direction pair shown as images (PNG names relative to the report).
struct HeldoutExample {
    Direction view, light;
    double psnr_db = 0;
    std::string truth_png, synth_png, error_png;
};

/// One captured sample of the real-camera path: its view as the simulator placed it, and
/// how far the directions measured from the plate's pose are from the truth.
struct MeasuredDirection {
    Direction true_view;
    double view_error_deg = 0, light_error_deg = 0;
    /// How far the measured view and light are from the pair's nominal ones (what the fit,
    /// on the sampling grid, assumes: see btf dataset verify).
    double view_off_nominal_deg = 0, light_off_nominal_deg = 0;
    /// The stored (rectified, normalised) capture against the ideal render of its true
    /// directions, over the texels the warp covered.
    double rectified_psnr_db = 0;
};

/// The real-camera path (`btf pipeline --camera perspective`): calibration from simulated
/// ChArUco boards and its residuals, one raw frame with the detected markers drawn, its
/// rectified result beside the ideal render of the true directions (and their error), the
/// measured directions against the truth, and the fit against one from ideal captures.
struct CameraPathSection {
    std::string camera_model;
    size_t board_images = 0;
    std::vector<double> board_rms_px;  ///< per board view used (calibration residuals)
    double calibration_rms_px = 0, focal_error_percent = 0, aspect_error_percent = 0;
    double principal_point_error_px = 0;
    std::string raw_frame_png;                        ///< empty when the shown sample gave no frame
    std::string rectified_png, ideal_png, error_png;  ///< empty when it was missing
    std::string shown_problem;                        ///< why the shown sample was missing
    Direction shown_view, shown_light;
    double rectified_psnr_db = 0;
    std::vector<MeasuredDirection> directions;  ///< every captured sample, in capture order
    std::vector<std::string> missing_reasons;   ///< the first few
    double ideal_heldout_psnr = 0, perspective_heldout_psnr = 0;
};

/// Everything the page shows. File names are relative to the report's folder. Sections
/// without data (no schedule, no rank sweep, no animation: the real-camera path) are left out.
struct PipelineReport {
    std::string surface, sampling, rig, capture_mode;
    int width = 0, height = 0, spp = 0;
    uint64_t seed = 0;

    /// excluded: pairs the schedule leaves out; dataset_excluded: those the dataset marks
    /// excluded (none in render-only mode, which captures every pair).
    size_t pairs = 0, scheduled = 0, excluded = 0, captured = 0, missing = 0, dataset_excluded = 0;
    double optimized_s = 0, naive_s = 0;  ///< estimated schedule totals
    double time_scale = 0;                ///< 0 in render-only mode
    std::string schedule_plot, schedule_naive_plot;
    std::string contact_sheet, basis_sheet;

    int view_rank = 0, light_rank = 0, pixel_rank = 0;
    size_t stored_values = 0, raw_values = 0;
    double fit_psnr = 0, energy = 0;
    /// How the ranks were chosen: "auto" (cross-validation, its table in `cross_validation`,
    /// the chosen row `cv_chosen`, margin `auto_margin`) or "energy".
    std::string rank_choice = "energy";
    std::string rank_choice_note;  ///< why cross-validation was not possible, if asked for
    CrossValidation cross_validation;
    size_t cv_chosen = 0;
    double auto_margin = 0;
    double model_bytes = 0, dataset_bytes = 0;  ///< model.ttex and the dataset's image files
    Evaluation captured_eval, heldout_eval;
    size_t heldout_pairs = 0;
    std::vector<RankPoint> sweep;
    std::vector<HeldoutExample> examples;
    /// The error images' scale (white: this |synthesis − truth| and above, radiance units)
    /// and its legend bar (SVG).
    double error_scale = 0;
    std::string error_legend;

    std::string animation;  ///< animated GIF
    std::string frames_dir;
    int frames = 0;
    /// The model on a shape (btf animate): its animated GIF and frames folder, if made.
    std::string shape, shape_animation, shape_frames_dir;

    std::vector<StageTime> stages;

    std::optional<CameraPathSection> camera_path;
};

/// Writes DIR/report.html and the plots it shows (atomically): DIR/rank_plot.svg and
/// DIR/storage_plot.svg with a rank sweep, DIR/camera_directions.svg and
/// DIR/camera_residuals.svg with a camera path.
/// Returns the report's path.
std::filesystem::path write_report(const std::filesystem::path& dir, const PipelineReport& r);

/// The page's HTML (the plots it links are written by write_report).
std::string report_html(const PipelineReport& r);

/// Every local file the page links (src= and href= values that are not URLs or anchors).
std::vector<std::string> linked_files(const std::string& html);

}  // namespace btf
