// The pipeline's HTML report and its plots.
#include "pipeline/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/svg.h"
#include "pipeline/svg_chart.h"

namespace btf {

namespace {

std::string esc(const std::string& s) {
    return xml_escape(s);
}

std::string db(double v) {
    return std::isfinite(v) ? fmt::format("{:.2f}", v) : "exact";
}

std::string angles(const Direction& d) {
    return fmt::format("({:.1f}°, {:.1f}°)", d.theta_deg().value, d.phi_deg().value);
}

/// `training`: the scored set is the one fitted; nearest and blend return its samples
/// themselves there, so their (rounding-level) errors are not shown as figures.
std::string evaluation_table(const Evaluation& e, const std::string& caption, bool training) {
    std::string s = fmt::format(
        "<table><caption>{}</caption><tr><th>method</th><th>stored values</th>"
        "<th>compression</th><th>RMSE</th><th>PSNR (dB)</th><th>worst sample PSNR (dB)</th></tr>\n",
        esc(caption));
    for (const auto& m : e.methods) {
        const bool copies = training && (m.name == "nearest" || m.name == "blend");
        s += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(m.name), m.stored_values ? fmt::format("{}", m.stored_values) : "–",
            m.compression > 0 ? fmt::format("{:.1f}×", m.compression) : "–",
            copies ? "0 (the samples)" : fmt::format("{:.5f}", m.rmse),
            copies ? "exact" : db(m.psnr_db), copies ? "exact" : db(m.worst_psnr_db));
    }
    s += fmt::format(
        "</table><p class=\"note\">{} samples scored; PSNR against the peak value "
        "{:.4g} of the scored images.</p>\n",
        e.samples.size(), e.peak);
    return s;
}

/// PSNR axis: from the lowest value to at most 60 dB (near-exact fits, e.g. full ranks on the
/// captured set, reach 150 dB and would flatten everything else; they are in the table).
void clip_psnr_axis(Chart& c) {
    double lo = 1e300, hi = -1e300;
    for (const auto& s : c.series)
        for (auto [x, y] : s.points)
            if (std::isfinite(y)) lo = std::min(lo, y), hi = std::max(hi, y);
    if (lo <= hi) c.y_range = std::pair{std::floor(lo) - 1, std::min(hi, 60.0) + 1};
}

Chart rank_chart(const PipelineReport& r) {
    Chart c;
    c.title = "Error against ranks";
    c.x_label = "core size Rv × Rl (basis images)";
    c.y_label = "PSNR (dB)";
    c.log_x = true;
    ChartSeries held{"held-out (fresh renders)", "#d62728", {}}, cap{"captured set", "#1f77b4", {}};
    for (const auto& p : r.sweep) {
        const double x = double(p.view_rank) * p.light_rank;
        held.points.push_back({x, p.heldout_psnr});
        cap.points.push_back({x, p.captured_psnr});
    }
    c.series = {cap, held};
    clip_psnr_axis(c);
    return c;
}

Chart storage_chart(const PipelineReport& r) {
    Chart c;
    c.title = "Error against storage: TensorTexture vs PCA";
    c.x_label = "stored values (floats)";
    c.y_label = "PSNR (dB)";
    c.log_x = true;
    ChartSeries tt_h{"TensorTexture, held-out", "#d62728", {}},
        pca_h{"PCA, held-out", "#ff7f0e", {}, true, true},
        tt_c{"TensorTexture, captured", "#1f77b4", {}},
        pca_c{"PCA, captured", "#17becf", {}, true, true};
    for (const auto& p : r.sweep) {
        const double x = double(p.stored_values);
        tt_h.points.push_back({x, p.heldout_psnr});
        pca_h.points.push_back({x, p.pca_heldout_psnr});
        tt_c.points.push_back({x, p.captured_psnr});
        pca_c.points.push_back({x, p.pca_captured_psnr});
    }
    c.series = {tt_c, pca_c, tt_h, pca_h};
    clip_psnr_axis(c);
    return c;
}

const char* kStyle = R"(
body { font-family: sans-serif; max-width: 1180px; margin: 2em auto; color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; } caption { text-align: left; font-weight: bold; padding: .3em 0; }
td, th { border: 1px solid #ccc; padding: .25em .6em; text-align: right; }
td:first-child, th:first-child { text-align: left; }
img { max-width: 100%; } img.px { image-rendering: pixelated; }
.note { color: #555; font-size: .9em; } figure { display: inline-block; margin: .4em; text-align: center; }
figcaption { font-size: .85em; color: #444; }
tr.chosen td { background: #fff4d6; }
)";

std::string header_section(const PipelineReport& r) {
    return fmt::format(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
        "<title>btfkit pipeline: {0} on {1}</title>\n<style>{2}</style></head><body>\n"
        "<h1>TensorTexture of <code>{0}</code>: acquisition to synthesis</h1>\n"
        "<p>Sampling <b>{1}</b> ({3} pairs) on rig <b>{4}</b>; captures {5}×{6}, {7} samples "
        "per texel, seed {8}. Capture: {9}.</p>\n",
        esc(r.surface), esc(r.sampling), kStyle, r.pairs, esc(r.rig), r.width, r.height, r.spp,
        r.seed, esc(r.capture_mode));
}

std::string stages_section(const PipelineReport& r) {
    double total = 0;
    std::string h = "<h2>Stages</h2>\n<table><tr><th>stage</th><th>wall time (s)</th></tr>\n";
    for (const auto& s : r.stages) {
        h += fmt::format("<tr><td>{}</td><td>{:.1f}</td></tr>\n", esc(s.name), s.seconds);
        total += s.seconds;
    }
    return h + fmt::format("<tr><td><b>total</b></td><td><b>{:.1f}</b></td></tr></table>\n", total);
}

std::string schedule_section(const PipelineReport& r) {
    return fmt::format(
        "<h2>Schedule</h2>\n<p>{} of {} pairs scheduled, {} excluded (camera and light too close, "
        "or out of reach). Estimated time on the real rig: <b>{}</b> in the optimized order "
        "against {} in the naive view-by-view order ({:.2f}× faster){}.</p>\n"
        "<img src=\"{}\" alt=\"optimized schedule\"><br>\n<img src=\"{}\" alt=\"naive "
        "schedule\">\n",
        r.scheduled, r.pairs, r.excluded, format_hms(r.optimized_s), format_hms(r.naive_s),
        r.optimized_s > 0 ? r.naive_s / r.optimized_s : 0.0,
        r.time_scale > 0
            ? fmt::format("; the simulated board ran {:.0f}× faster than real time", r.time_scale)
            : "",
        esc(r.schedule_plot), esc(r.schedule_naive_plot));
}

/// How the ranks were chosen, in words, with the cross-validation table when it chose them.
std::string rank_choice_text(const PipelineReport& r) {
    if (r.rank_choice != "auto" || r.cross_validation.rows.empty())
        return fmt::format(
            "chosen to keep {:.4g} of each mode's energy{}", r.energy,
            r.rank_choice_note.empty()
                ? std::string()
                : fmt::format(" (cross-validation not possible: {})", esc(r.rank_choice_note)));
    const CrossValidation& cv = r.cross_validation;
    double best = -1e300;
    for (const auto& row : cv.rows) best = std::max(best, row.spacing_corrected_psnr_db);
    return fmt::format(
        "chosen by cross-validation: the smallest model whose held-out PSNR, taken to the full "
        "sampling's spacing, is within {:.2f} dB of the best candidate's ({} against {} dB; {} "
        "held-out pairs, every {}th texel){}",
        r.auto_margin, db(cv.rows[r.cv_chosen].spacing_corrected_psnr_db), db(best),
        cv.held_out_pairs, cv.texel_step,
        r.pixel_rank > 0
            ? fmt::format(
                  ". The pixel mode is truncated: the basis of {} images is stored as {} "
                  "orthonormal images and their weights. At full view and light ranks such a "
                  "model is the (uncentred) principal component analysis of the captures with its "
                  "coefficients interpolated between the sampled directions; truncating the "
                  "pixel mode drops the components that interpolate worst, so on novel "
                  "directions it can score above the whole basis",
                  r.view_rank * r.light_rank, r.pixel_rank)
            : std::string());
}

std::string cross_validation_table(const PipelineReport& r) {
    if (r.rank_choice != "auto" || r.cross_validation.rows.empty()) return "";
    std::string h =
        "<table><caption>Cross-validation on the captures (every 4th sample of each ring of "
        "views and of lights held out, the rest fitted, the held-out pairs synthesized)"
        "</caption><tr><th>ranks (view, light[, pixel])</th><th>.ttex bytes (half float)</th>"
        "<th>held-out RMSE</th><th>held-out PSNR (dB)</th><th>at the full spacing (dB)</th>"
        "</tr>\n";
    for (size_t i = 0; i < r.cross_validation.rows.size(); ++i) {
        const CrossValidationRow& row = r.cross_validation.rows[i];
        h += fmt::format(
            "<tr{}><td>{}{}</td><td>{:.0f}</td><td>{:.5f}</td><td>{}</td><td>{}</td></tr>\n",
            i == r.cv_chosen ? " class=\"chosen\"" : "", rank_text(row.ranks),
            i == r.cv_chosen ? " chosen" : "", row.storage_bytes, row.rmse, db(row.psnr_db),
            db(row.spacing_corrected_psnr_db));
    }
    return h +
           "</table><p class=\"note\">A held-out sample lies in a gap twice the sampling's "
           "spacing, which favours small ranks; the last column takes the error beyond the "
           "fit's own to the real spacing (halved in mean square, the rate of interpolation across "
           "shadow edges), and the ranks are chosen by it.</p>\n";
}

std::string captures_and_model_sections(const PipelineReport& r) {
    return fmt::format(
               "<h2>Captures</h2>\n<p>{} of the {} pairs captured ({} excluded by the rig, "
               "{} scheduled but not captured{}). Views down (ring order), lights across; dark "
               "tiles were not captured.</p>\n"
               "<img src=\"{}\" alt=\"contact sheet of the captures\">\n",
               r.captured, r.pairs, r.dataset_excluded, r.missing,
               r.time_scale > 0 || r.excluded == 0
                   ? std::string()
                   : fmt::format("; render-only, so the {} pairs the rig would exclude are "
                                 "rendered too",
                                 r.excluded),
               esc(r.contact_sheet)) +
           fmt::format(
               "<h2>Model</h2>\n<p>Ranks (view {}, light {}{}) {}: {} stored values, {:.1f}× "
               "fewer than the {} image values; <code>model.ttex</code> (half-float basis) is "
               "{:.1f} MB against {:.1f} MB of captured images ({:.2f}× smaller). PSNR of the "
               "model on the captured samples: {} dB (as in the table below).</p>\n{}<p>Leading "
               "basis images (view "
               "factors down, light factors across; mid-grey is zero):</p>\n"
               "<img class=\"px\" src=\"{}\" alt=\"basis images\">\n",
               r.view_rank, r.light_rank,
               r.pixel_rank > 0 ? fmt::format(", pixel {}", r.pixel_rank) : "", rank_choice_text(r),
               r.stored_values,
               r.stored_values ? double(r.raw_values) / double(r.stored_values) : 0.0, r.raw_values,
               r.model_bytes / 1e6, r.dataset_bytes / 1e6,
               r.model_bytes > 0 ? r.dataset_bytes / r.model_bytes : 0.0,
               db(r.captured_eval.methods.empty() ? r.fit_psnr
                                                  : r.captured_eval.methods[0].psnr_db),
               cross_validation_table(r), esc(r.basis_sheet));
}

std::string sweep_table(const PipelineReport& r) {
    std::string h =
        fmt::format(
            "<p>The rank sweep refits the model at smaller and larger ranks, each with "
            "its whole basis, to the same completed captures and scores each on both "
            "sets, beside PCA at the same storage; {}.</p>\n",
            r.pixel_rank > 0 ? "the reported model truncates its pixel mode, so it is "
                               "not one of them (see the tables above)"
                             : "the reported model's row is marked") +
        "<table><caption>Rank sweep</caption><tr><th>ranks (view, light)</th><th>stored "
        "values</th><th>captured PSNR</th><th>held-out PSNR</th><th>PCA components</th>"
        "<th>PCA captured PSNR</th><th>PCA held-out PSNR</th></tr>\n";
    for (const auto& p : r.sweep)
        h += fmt::format(
            "<tr{}><td>({}, {}){}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
            "<td>{}</td></tr>\n",
            p.chosen ? " class=\"chosen\"" : "", p.view_rank, p.light_rank,
            p.chosen ? " reported" : "", p.stored_values, db(p.captured_psnr), db(p.heldout_psnr),
            p.pca_components, db(p.pca_captured_psnr), db(p.pca_heldout_psnr));
    return h + "</table>\n";
}

/// The held-out table in words: the model against PCA at equal storage and blending.
std::string heldout_summary(const PipelineReport& r) {
    const auto& m = r.heldout_eval.methods;
    if (m.size() < 4) return "";
    auto versus = [](double a, double b) {
        return a >= b ? fmt::format("{:.2f} dB above", a - b)
                      : fmt::format("{:.2f} dB below", b - a);
    };
    return fmt::format(
        "<p>In words: on directions that were not captured the TensorTexture scores {} dB, "
        "{} PCA at equal storage ({} dB) and {} blending the measured images with the same "
        "interpolation weights ({} dB); the nearest sample scores {} dB. On the captured set "
        "the model scores {} dB, PCA {} dB (nearest and blend return the samples themselves "
        "there).</p>\n",
        db(m[0].psnr_db), versus(m[0].psnr_db, m[1].psnr_db), db(m[1].psnr_db),
        versus(m[0].psnr_db, m[3].psnr_db), db(m[3].psnr_db), db(m[2].psnr_db),
        r.captured_eval.methods.empty() ? "–" : db(r.captured_eval.methods[0].psnr_db),
        r.captured_eval.methods.size() < 2 ? "–" : db(r.captured_eval.methods[1].psnr_db));
}

std::string errors_section(const PipelineReport& r) {
    std::string h =
        "<h2>Errors</h2>\n<p>What the tables show: each row is one way to produce the images of "
        "a set of direction pairs, scored against the images themselves. <b>tensortexture</b> "
        "is the model this report is about; <b>pca-K</b> is the best linear model with as many "
        "stored values (K principal images of the captures); <b>nearest</b> copies the closest "
        "captured sample and <b>blend</b> mixes the captured images with the model's "
        "interpolation weights, both storing every capture. The first table scores the "
        "captured pairs (what the model was fitted to: how much it loses by compression); the "
        "second scores pairs that were never captured, rendered fresh (how well it predicts "
        "new directions, which is what it is for). RMSE is over every value in radiance units; "
        "PSNR is against the peak of the scored images; the worst sample is the single image "
        "scored lowest.</p>\n";
    h += evaluation_table(r.captured_eval, "On the captured set", true);
    h += evaluation_table(r.heldout_eval,
                          fmt::format("On {} held-out pairs rendered fresh (directions between "
                                      "the samples)",
                                      r.heldout_pairs),
                          false);
    h += heldout_summary(r);
    h += "<p class=\"note\">pca-K: PCA of the image ensemble with K components at the "
         "TensorTexture's storage (held-out: the PCA coefficients of the neighbouring samples "
         "blended with the model's interpolation weights); "
         "nearest: the closest measured sample; blend: the measured images blended with the "
         "model's interpolation weights.</p>\n";
    if (r.sweep.empty()) return h;
    h += "<img src=\"rank_plot.svg\" alt=\"error against ranks\"> "
         "<img src=\"storage_plot.svg\" alt=\"error against storage\">\n";
    return h + sweep_table(r);
}

/// One image with its caption, pixelated when scaled up.
std::string figure(int width, const std::string& src, const char* alt, const char* caption) {
    return fmt::format(
        "<figure><img class=\"px\" width=\"{}\" src=\"{}\" alt=\"{}\"><figcaption>{}"
        "</figcaption></figure>\n",
        width, esc(src), alt, caption);
}

std::string examples_section(const PipelineReport& r) {
    const int tile = std::max(128, std::min(256, r.width));
    std::string h = fmt::format(
        "<h2>Held-out directions: ground truth, synthesis, error</h2>\n"
        "<p>{} of the held-out pairs, under lights as far apart as the held-out set allows. "
        "Each row: the fresh render at a direction pair that was not captured, the "
        "TensorTexture's synthesis there, and their difference |synthesis − truth| (mean over "
        "channels) in the images' radiance units, on one scale for every row: black is 0, "
        "white {} and above (the legend below; the peak value of the held-out images is "
        "{:.4g}).</p>\n",
        r.examples.size(), fmt::format("{:g}", r.error_scale), r.heldout_eval.peak);
    if (!r.error_legend.empty())
        h += fmt::format("<img src=\"{}\" alt=\"error scale: 0 to {:g}\">\n", esc(r.error_legend),
                         r.error_scale);
    for (const auto& e : r.examples)
        h += fmt::format("<div><p>view {} light {}: PSNR {} dB</p>\n", angles(e.view),
                         angles(e.light), db(e.psnr_db)) +
             figure(tile, e.truth_png, "truth", "ground truth (rendered)") +
             figure(tile, e.synth_png, "synthesis", "TensorTexture synthesis") +
             figure(tile, e.error_png, "error", "|synthesis − truth|") + "</div>\n";
    return h;
}

std::string animation_sections(const PipelineReport& r) {
    if (r.frames == 0 && r.shape_animation.empty()) return "";
    std::string h =
        r.frames == 0
            ? std::string()
            : fmt::format(
                  "<h2>Orbit animation</h2>\n<p>{} synthesized frames: the view circles at θ = "
                  "45°, the "
                  "light turns the other way while rising and falling between 30° and 60°. "
                  "Frames as PNG in <a href=\"{}/\">{}/</a>.</p>\n"
                  "<img class=\"px\" width=\"{}\" src=\"{}\" alt=\"orbit animation\">\n",
                  r.frames, esc(r.frames_dir), esc(r.frames_dir), std::max(256, r.width),
                  esc(r.animation));
    if (!r.shape_animation.empty())
        h += fmt::format(
            "<h2>On a shape</h2>\n<p>The TensorTexture mapped on a {0} and ray traced "
            "(<code>btf animate</code>): every pixel is evaluated for its own view and light "
            "directions in the surface's tangent frame, so the relief's shading, parallax and "
            "shadows follow the curvature; faces turned from the light are black. Camera and "
            "light orbit the axis. Frames in <a href=\"{1}/\">{1}/</a>.</p>\n"
            "<img src=\"{2}\" alt=\"animation on a {0}\">\n",
            esc(r.shape), esc(r.shape_frames_dir), esc(r.shape_animation));
    return h;
}

Chart directions_chart(const CameraPathSection& c) {
    Chart ch;
    ch.title = "Measured directions against the true pose";
    ch.x_label = "captured sample (capture order)";
    ch.y_label = "angle to the truth (degrees)";
    ChartSeries view{"view", "#d62728", {}}, light{"light", "#1f77b4", {}},
        bar{"0.25° (the issue's bar for views)", "#888888", {}, false, true};
    for (size_t i = 0; i < c.directions.size(); ++i) {
        view.points.push_back({double(i), c.directions[i].view_error_deg});
        light.points.push_back({double(i), c.directions[i].light_error_deg});
    }
    bar.points = {{0.0, 0.25}, {double(std::max<size_t>(c.directions.size(), 2) - 1), 0.25}};
    ch.series = {view, light, bar};
    return ch;
}

Chart residuals_chart(const CameraPathSection& c) {
    Chart ch;
    ch.title = "Calibration residuals";
    ch.x_label = "board view";
    ch.y_label = "RMS reprojection error (px)";
    ChartSeries views{"per board view", "#1f77b4", {}},
        all{fmt::format("all views: {:.3f} px", c.calibration_rms_px), "#d62728", {}, false, true};
    for (size_t i = 0; i < c.board_rms_px.size(); ++i)
        views.points.push_back({double(i + 1), c.board_rms_px[i]});
    const double last = double(std::max<size_t>(c.board_rms_px.size(), 2));
    all.points = {{1.0, c.calibration_rms_px}, {last, c.calibration_rms_px}};
    ch.series = {views, all};
    ch.y_range = std::pair{0.0, std::max(
                                    0.5, 1.2 * [&] {
                                        double m = c.calibration_rms_px;
                                        for (double v : c.board_rms_px) m = std::max(m, v);
                                        return m;
                                    }())};
    return ch;
}

/// Mean and max of the measured-direction errors per ring of views (true theta to 5 deg).
std::string direction_table(const CameraPathSection& c) {
    struct Ring {
        size_t n = 0;
        double sum = 0, max_view = 0, max_light = 0, max_nominal = 0;
        std::vector<double> psnr;
    };
    std::map<int, Ring> rings;
    Ring all;
    for (const MeasuredDirection& d : c.directions) {
        for (Ring* g : {&rings[int(std::lround(d.true_view.theta_deg().value / 5)) * 5], &all}) {
            ++g->n;
            g->sum += d.view_error_deg;
            g->max_view = std::max(g->max_view, d.view_error_deg);
            g->max_light = std::max(g->max_light, d.light_error_deg);
            g->max_nominal =
                std::max({g->max_nominal, d.view_off_nominal_deg, d.light_off_nominal_deg});
            g->psnr.push_back(d.rectified_psnr_db);
        }
    }
    std::string h =
        "<table><caption>Measured directions against the true (perturbed) pose</caption>"
        "<tr><th>view θ (to 5°)</th><th>samples</th><th>mean view error (°)</th><th>max view "
        "error (°)</th><th>max light error (°)</th><th>max off nominal (°)</th><th>rectified "
        "PSNR, min / median (dB)</th></tr>\n";
    auto row = [&](const std::string& name, Ring g) {
        std::sort(g.psnr.begin(), g.psnr.end());
        h += fmt::format(
            "<tr><td>{}</td><td>{}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}</td><td>{:.3f}"
            "</td><td>{} / {}</td></tr>\n",
            name, g.n, g.n ? g.sum / double(g.n) : 0.0, g.max_view, g.max_light, g.max_nominal,
            g.psnr.empty() ? "–" : db(g.psnr.front()),
            g.psnr.empty() ? "–" : db(g.psnr[g.psnr.size() / 2]));
    };
    for (const auto& [theta, g] : rings) row(fmt::format("{}°", theta), g);
    row("<b>all</b>", all);
    return h + "</table>\n";
}

std::string camera_path_section(const CameraPathSection& c) {
    std::string h = fmt::format(
        "<h2>Real camera path</h2>\n<p>The simulated real camera <b>{}</b> (perspective, "
        "lens distortion, vignetting, sensor noise and clipping, a drifting lamp) photographs "
        "the sample plate; each capture is an HDR exposure series, rectified through the "
        "plate's markers with the <i>calibrated</i> intrinsics, normalised by the white "
        "reference patch and fitted like the ideal captures.</p>\n"
        "<h3>Calibration</h3>\n<p>{} of {} simulated ChArUco board views used: RMS "
        "reprojection error <b>{:.3f} px</b>; focal length off by <b>{:+.3f} %</b>, aspect "
        "ratio fy/fx by {:+.3f} %, principal point by {:.1f} px (against the simulated "
        "camera).</p>\n<img src=\"camera_residuals.svg\" alt=\"calibration residuals\">\n",
        esc(c.camera_model), c.board_rms_px.size(), c.board_images, c.calibration_rms_px,
        c.focal_error_percent, c.aspect_error_percent, c.principal_point_error_px);
    h += fmt::format("<h3>One capture: view {}, light {}</h3>\n", angles(c.shown_view),
                     angles(c.shown_light));
    if (!c.raw_frame_png.empty())
        h += fmt::format(
            "<figure><img width=\"480\" src=\"{}\" alt=\"raw frame\"><figcaption>raw frame "
            "(longest exposure), detected markers (green, ids) and chessboard corners (crosses)"
            "</figcaption></figure>\n",
            esc(c.raw_frame_png));
    if (!c.rectified_png.empty())
        h += "<div>" + figure(256, c.rectified_png, "rectified", "rectified, normalised capture") +
             figure(256, c.ideal_png, "ideal", "ideal render of the true directions") +
             figure(256, c.error_png, "error", "error (white: a quarter of the peak)") +
             fmt::format(
                 "</div>\n<p>PSNR of the rectified capture against the ideal render: "
                 "{} dB inside the valid mask.</p>\n",
                 db(c.rectified_psnr_db));
    else
        h += fmt::format("<p>This sample is missing: {}</p>\n", esc(c.shown_problem));
    h += "<h3>Measured directions</h3>\n" + direction_table(c) +
         "<p class=\"note\">Off nominal: how far the measured directions are from the pair's "
         "(the fit places every sample on the sampling grid; <code>btf dataset verify</code> "
         "warns past 1°). Rectified PSNR: each stored capture against the ideal render of its "
         "true directions, over the texels the warp covered.</p>\n";
    if (!c.directions.empty())
        h += "<img src=\"camera_directions.svg\" alt=\"measured direction errors\">\n";
    if (!c.missing_reasons.empty()) {
        h += "<p>Missing samples:</p><ul>\n";
        for (const std::string& m : c.missing_reasons) h += "<li>" + esc(m) + "</li>\n";
        h += "</ul>\n";
    }
    h += fmt::format(
        "<h3>Fit</h3>\n<p>Held-out PSNR of the TensorTexture fitted from the camera path: "
        "<b>{} dB</b>, against {} dB for one fitted at the same ranks from ideal (orthographic, "
        "exact-direction) captures of the same surface (difference {:+.2f} dB).</p>\n",
        db(c.perspective_heldout_psnr), db(c.ideal_heldout_psnr),
        c.perspective_heldout_psnr - c.ideal_heldout_psnr);
    return h;
}

}  // namespace

std::string report_html(const PipelineReport& r) {
    std::string h = header_section(r);
    if (!r.stages.empty()) h += stages_section(r);
    if (!r.schedule_plot.empty()) h += schedule_section(r);
    if (!r.contact_sheet.empty()) h += captures_and_model_sections(r);
    if (r.camera_path) h += camera_path_section(*r.camera_path);
    if (!r.heldout_eval.methods.empty()) h += errors_section(r);
    if (!r.examples.empty()) h += examples_section(r);
    return h + animation_sections(r) +
           "<p class=\"note\">Written by <code>btf pipeline</code> (btfkit).</p>\n</body></html>\n";
}

std::vector<std::string> linked_files(const std::string& html) {
    static const std::regex attr(R"re((?:src|href)="([^"]*)")re");
    std::vector<std::string> out;
    for (auto it = std::sregex_iterator(html.begin(), html.end(), attr);
         it != std::sregex_iterator(); ++it) {
        const std::string v = (*it)[1].str();
        if (v.empty() || v[0] == '#' || v.find(':') != std::string::npos) continue;
        out.push_back(v);
    }
    return out;
}

std::filesystem::path write_report(const std::filesystem::path& dir, const PipelineReport& r) {
    if (!r.sweep.empty()) {
        write_file_atomically(dir / "rank_plot.svg", chart_svg(rank_chart(r)));
        write_file_atomically(dir / "storage_plot.svg", chart_svg(storage_chart(r)));
    }
    if (r.camera_path) {
        if (!r.camera_path->directions.empty())
            write_file_atomically(dir / "camera_directions.svg",
                                  chart_svg(directions_chart(*r.camera_path)));
        write_file_atomically(dir / "camera_residuals.svg",
                              chart_svg(residuals_chart(*r.camera_path)));
    }
    const auto page = dir / "report.html";
    write_file_atomically(page, report_html(r));
    return page;
}

}  // namespace btf
