// btf pipeline: plan → capture (simulated GRBL board on a pty, simulated camera) → fit →
// evaluate (captured and held-out, with baselines) → synthesize an orbit → report.
#include "pipeline/pipeline.h"

#include <fmt/format.h>

#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <set>

#include "acquisition/capture_runner.h"
#include "acquisition/grbl_capture_rig.h"
#include "acquisition/simulated_camera.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/error.h"
#include "core/gif.h"
#include "core/image_ops.h"
#include "core/srgb.h"
#include "fitting/basis_sheet.h"
#include "fitting/cross_validation.h"
#include "fitting/dataset_tensor.h"
#include "fitting/evaluation.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"
#include "pipeline/animate.h"
#include "pipeline/heldout_examples.h"
#include "pipeline/svg_chart.h"
#include "rig/grbl_simulator.h"
#include "rig/schedule.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

/// One run: its options, its folder, the report it fills, and the stage announcements and
/// timings (progress on stderr unless quiet).
class Run {
  public:
    explicit Run(const PipelineOptions& options) : o(options), out(options.out) {
        r.surface = o.surface;
        r.seed = o.seed;
        r.spp = o.spp;
        r.energy = o.energy;
    }
    void begin(const std::string& name) {
        name_ = name;
        t0_ = Clock::now();
        if (!o.quiet) std::fprintf(stderr, "btf pipeline: %s ...\n", name.c_str());
    }
    void end(const std::string& summary) {
        const double s = seconds_since(t0_);
        r.stages.push_back({name_, s});
        if (!o.quiet)
            std::fprintf(stderr, "btf pipeline: %s done in %.1f s%s%s\n", name_.c_str(), s,
                         summary.empty() ? "" : ": ", summary.c_str());
    }

    const PipelineOptions& o;
    const fs::path out;
    PipelineReport r;

  private:
    std::string name_;
    Clock::time_point t0_;
};

void check_options(const PipelineOptions& o) {
    if (o.size < 8) throw InputError("size", fmt::format("{}: at least 8 texels", o.size));
    if (o.time_scale < 0)
        throw InputError("time_scale",
                         fmt::format("{}: must be positive (0: automatic)", o.time_scale));
    if (o.frames < 2) throw InputError("frames", fmt::format("{}: at least 2", o.frames));
    if (o.ranks != "auto" && o.ranks != "energy")
        throw InputError("ranks", fmt::format("'{}' is not auto or energy", o.ranks));
    if (o.sweep_points < 1)
        throw InputError("sweep_points", fmt::format("{}: at least 1", o.sweep_points));
    if (o.completion_fits < 1)
        throw InputError("completion_fits", fmt::format("{}: at least 1", o.completion_fits));
}

/// True when every entry of `dir` is a name a capture writes (a run killed while creating
/// the folder leaves images/ and temporaries, but no manifest yet).
bool only_capture_files(const fs::path& dir) {
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
        const std::string name = f.path().filename().string();
        if (name == "images" || name == "inputs" || name == "journal.log" ||
            name == "capture.yaml" || name == ".write-test" || is_atomic_temporary_name(name))
            continue;
        return false;
    }
    return !ec;
}

/// Removes a dataset folder an earlier run left (one that is a dataset, holds only what a
/// killed capture writes, or is empty).
void clear_dataset_dir(const fs::path& dir) {
    if (!fs::exists(dir)) return;
    if (!fs::is_directory(dir) || (!fs::exists(dir / "dataset.yaml") && !only_capture_files(dir)))
        throw InputError(dir.string(), "exists and is not a dataset folder; will not replace it");
    fs::remove_all(dir);
}

/// Axis positions against time along a schedule (moves, then settle + exposure at rest).
Chart schedule_chart(const Schedule& s, const std::string& title, double x_max) {
    static const char* colors[kAxisCount] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
    Chart c;
    c.title = title;
    c.x_label = "time (s, estimated)";
    c.y_label = "axis position (degrees)";
    c.width = 900;
    c.height = 320;
    c.x_range = std::pair{0.0, x_max};
    const double dwell = s.rig.settle_s + s.rig.exposure_s;
    for (int a = 0; a < kAxisCount; ++a) {
        ChartSeries series;
        series.label = std::string(axis_name(Axis(a)));
        series.color = colors[a];
        series.markers = false;
        double t = 0;
        series.points.push_back({0.0, s.rig.axes[size_t(a)].home_deg});
        for (const auto& step : s.steps) {
            t += step.move_s;
            series.points.push_back({t, step.axes.deg[size_t(a)]});
            t += dwell;
            series.points.push_back({t, step.axes.deg[size_t(a)]});
        }
        c.series.push_back(std::move(series));
    }
    return c;
}

/// The rank pairs of the sweep: fractions of the full ranks plus the chosen one.
std::vector<std::pair<int, int>> sweep_ranks(int views, int lights, int rv, int rl, int points) {
    std::set<std::pair<int, int>> set{{rv, rl}};
    // Fractions of the full ranks from 0.15 to 1, evenly spaced.
    for (int i = 0; i < points; ++i) {
        const double f = points == 1 ? 1.0 : 0.15 + 0.85 * double(i) / double(points - 1);
        set.insert(
            {std::max(1, int(std::lround(views * f))), std::max(1, int(std::lround(lights * f)))});
    }
    std::vector<std::pair<int, int>> out(set.begin(), set.end());
    std::sort(out.begin(), out.end(),
              [](auto a, auto b) { return a.first * a.second < b.first * b.second; });
    return out;
}

CaptureReport capture_on_rig(Dataset& d, const Schedule& schedule, Camera& camera, double scale,
                             bool quiet, std::string* mode) {
    const RigModel& rig = schedule.rig;
    std::vector<std::unique_ptr<GrblSimulator>> boards;
    RigDriverOptions ro;
    ro.timing.banner_wait = std::chrono::milliseconds(300);
    ro.timing.reply_timeout = std::chrono::milliseconds(3000);
    ro.timing.watchdog = std::chrono::milliseconds(2000);
    ro.timing.poll = std::chrono::milliseconds(10);
    std::vector<std::string> where;
    for (const auto& c : rig.controllers) {
        GrblSimulatorOptions so = simulator_for_rig(rig, c.name);
        so.time_scale = scale;
        boards.push_back(std::make_unique<GrblSimulator>(so));
        ro.addresses[c.name] = boards.back()->address();
        where.push_back(fmt::format("{} on {}", c.name, boards.back()->address()));
    }
    GrblCaptureRig grbl(rig, ro);
    RigConnection conn{&grbl, [&](const AxisPositions& p) { return forward_kinematics(rig, p); }};
    std::vector<CaptureStep> steps;
    for (const auto& s : schedule.steps) steps.push_back({s.view, s.light, s.axes, s.move_s});
    CaptureOptions o;
    o.quiet = quiet;
    o.settle_wait_s = rig.settle_s / scale;
    o.exposure_wait_s = rig.exposure_s / scale;
    o.capture_estimate_s = rig.settle_s + rig.exposure_s;
    o.rig_backoff_s = 0.1;
    *mode = fmt::format(
        "simulated GRBL board{} ({}) on a pseudo-terminal at time scale {:.0f}x, "
        "simulated camera",
        boards.size() > 1 ? "s" : "", fmt::join(where, ", "), scale);
    return run_capture(d, steps, camera, &conn, o);
}

/// 1. Plan the optimized and the naive schedule and plot both on one time scale.
Schedule plan(Run& run) {
    PipelineReport& r = run.r;
    run.begin("plan");
    const RigModel rig = load_rig(run.o.rig);
    const Sampling sampling = load_sampling(run.o.sampling);
    PlanOptions po;
    po.seed = run.o.seed;
    Schedule schedule = plan_schedule(rig, sampling, po);
    po.order = PlanOrder::Naive;
    const Schedule naive = plan_schedule(rig, sampling, po);
    write_schedule(run.out / "schedule.yaml", schedule);
    const double x_max = std::max(schedule.total_s, naive.total_s);
    r.schedule_plot = "schedule_plot.svg";
    r.schedule_naive_plot = "schedule_naive_plot.svg";
    write_file_atomically(
        run.out / r.schedule_plot,
        chart_svg(schedule_chart(schedule, "Optimized order: axes over time", x_max)));
    write_file_atomically(
        run.out / r.schedule_naive_plot,
        chart_svg(schedule_chart(naive, "Naive order (view by view): axes over time", x_max)));
    r.sampling = sampling.name;
    r.rig = rig.name;
    r.pairs = sampling.pair_count();
    r.scheduled = schedule.steps.size();
    r.excluded = schedule.excluded.size();
    r.optimized_s = schedule.total_s;
    r.naive_s = naive.total_s;
    run.end(fmt::format("{} steps, {} excluded, {} (naive order {})", r.scheduled, r.excluded,
                        format_hms(schedule.total_s), format_hms(naive.total_s)));
    return schedule;
}

/// A fresh dataset folder for `sampling` (an earlier run's replaced) opened for capture.
Dataset new_dataset(const fs::path& dir, const Sampling& sampling, const std::string& rig,
                    const SimulatedCamera& camera, uint64_t seed,
                    const std::vector<ExcludedPair>& excluded = {}) {
    clear_dataset_dir(dir);
    Dataset d = make_dataset(dir, sampling, rig, camera.description(), seed, camera.width(),
                             camera.height(), 3);
    for (const auto& x : excluded)
        for (auto& e : d.entries)
            if (e.view == x.view && e.light == x.light) e.status = SampleStatus::Excluded;
    return open_capture_dataset(std::move(d), false, {});
}

/// Contact sheet of the captures: views down, lights across; uncaptured tiles dark grey.
void write_capture_sheet(const fs::path& path, const Dataset& d) {
    const int lights = int(d.sampling.lights.size()), views = int(d.sampling.views.size());
    const int tw = std::clamp(1200 / std::max(1, lights), 8, 64);
    TileSheet sheet(lights, views, tw, std::max(1, tw * d.height / std::max(1, d.width)));
    for (int v = 0; v < views; ++v)
        for (int l = 0; l < lights; ++l) {
            const DatasetEntry* e = d.find(v, l);
            if (e && e->status == SampleStatus::Captured)
                sheet.draw(l, v, load_sample_image(d, *e));
            else
                sheet.fill(l, v, 64);
        }
    sheet.write_png(path);
}

/// The captured dataset and the simulated camera (the held-out renders use it too).
struct Captured {
    std::unique_ptr<SimulatedCamera> camera;
    Dataset dataset;
};

/// 2. Capture the schedule on the simulated rig (or render every pair, without one).
Captured capture(Run& run, const Schedule& schedule) {
    const PipelineOptions& o = run.o;
    PipelineReport& r = run.r;
    run.begin(o.no_rig ? "capture (render-only)" : "capture (simulated rig)");
    RenderOptions ro;
    ro.size = o.size;
    ro.spp = o.spp;
    auto camera_ptr = std::make_unique<SimulatedCamera>(o.surface, ro);
    SimulatedCamera& camera = *camera_ptr;
    const fs::path dir = run.out / "dataset";
    Dataset dataset =
        o.no_rig ? new_dataset(dir, schedule.sampling, "none (render-only)", camera, o.seed)
                 : new_dataset(dir, schedule.sampling, schedule.rig.name, camera, o.seed,
                               schedule.excluded);
    if (o.no_rig) {
        r.capture_mode = "render-only (no rig), simulated camera";
        CaptureOptions co;
        co.quiet = o.quiet;
        run_capture(dataset, {}, camera, nullptr, co);
    } else {
        r.time_scale = o.time_scale > 0
                           ? o.time_scale
                           : std::max(1.0, std::ceil(schedule.total_s / o.motion_target_s));
        capture_on_rig(dataset, schedule, camera, r.time_scale, o.quiet, &r.capture_mode);
    }
    dataset = read_dataset(dir);
    r.captured = dataset.count(SampleStatus::Captured);
    r.missing = dataset.count(SampleStatus::Missing);
    r.dataset_excluded = dataset.count(SampleStatus::Excluded);
    r.width = dataset.width;
    r.height = dataset.height;
    r.contact_sheet = "captures.png";
    write_capture_sheet(run.out / r.contact_sheet, dataset);
    run.end(fmt::format("{} captured, {} missing, {} excluded", r.captured, r.missing,
                        r.dataset_excluded));
    return {std::move(camera_ptr), std::move(dataset)};
}

/// 3. Held-out directions (between the samples), rendered fresh.
Dataset render_heldout(Run& run, const Sampling& sampling, SimulatedCamera& camera) {
    run.begin("render held-out directions");
    const Sampling held_s = heldout_sampling(sampling);
    const fs::path dir = run.out / "heldout";
    Dataset held = new_dataset(dir, held_s, "none (render-only)", camera, run.o.seed ^ 0x5eedull);
    CaptureOptions co;
    co.quiet = true;
    run_capture(held, {}, camera, nullptr, co);
    held = read_dataset(dir);
    run.r.heldout_pairs = held.count(SampleStatus::Captured);
    run.end(fmt::format("{} views x {} lights", held_s.views.size(), held_s.lights.size()));
    return held;
}

/// The reported model and what the rank sweep fits and scores against.
struct Fitted {
    DatasetTensor train, test;
    /// The training tensor as the reported model completed it (every sample present): the
    /// sweep's models are fitted to it, one ST-HOSVD each instead of a completion loop each.
    DataTensor completed;
    TensorTexture model;
};

/// 4. Fit the TensorTexture, its ranks chosen by cross-validation (or by energy).
Fitted fit(Run& run, const Dataset& dataset, const Dataset& held) {
    PipelineReport& r = run.r;
    Fitted f{load_dataset_tensor(dataset, run.o.quiet), load_dataset_tensor(held, true), {}, {}};
    TuckerOptions to;
    to.energy = run.o.energy;
    r.rank_choice = run.o.ranks;
    if (run.o.ranks == "auto") {
        run.begin("cross-validate");
        CrossValidationOptions co;
        co.candidates = default_candidates(f.train.tensor);
        co.folds = 1;
        try {
            r.cross_validation = cross_validate(f.train.tensor, f.train.views, f.train.lights, co);
        } catch (const InputError& e) {
            // Rings too small to hold a sample out: the energy choice instead, said so.
            r.rank_choice = "energy";
            r.rank_choice_note = e.what();
            run.end(fmt::format("not possible ({}); ranks by energy", e.what()));
        }
        if (r.rank_choice == "auto") {
            r.cv_chosen = choose_by_margin(r.cross_validation, run.o.auto_margin);
            r.auto_margin = run.o.auto_margin;
            const CrossValidationRow& c = r.cross_validation.rows[r.cv_chosen];
            to.ranks = c.ranks;
            if (!run.o.quiet)
                std::fprintf(stderr, "%s",
                             format_cross_validation(r.cross_validation, r.cv_chosen).c_str());
            run.end(
                fmt::format("ranks {}, held-out PSNR {:.2f} dB", rank_text(c.ranks), c.psnr_db));
        }
    }
    run.begin("fit");
    f.completed = f.train.tensor;
    to.completion_max_iterations = run.o.completion_fits;
    f.model = fit_tensor_texture(f.completed, f.train.views, f.train.lights, to);
    for (int v = 0; v < f.completed.views(); ++v)
        for (int l = 0; l < f.completed.lights(); ++l) f.completed.set_present(v, l, true);
    // Half-float basis, as `btf fit` writes by default (the report evaluates the model in
    // memory; half storage costs < 0.01 dB).
    write_ttex(run.out / "model.ttex", f.model, TtexStorage::Half);
    r.model_bytes = double(fs::file_size(run.out / "model.ttex"));
    r.dataset_bytes = 0;
    for (const DatasetEntry& e : dataset.entries)
        if (!e.file.empty()) {
            std::error_code ec;
            const uintmax_t n = fs::file_size(dataset.dir / e.file, ec);
            if (!ec) r.dataset_bytes += double(n);
        }
    const TuckerModel& t = f.model.tucker;
    r.view_rank = t.view_rank();
    r.light_rank = t.light_rank();
    r.pixel_rank = t.pixel_rank();
    r.stored_values = t.stored_values();
    r.raw_values = f.model.views.size() * f.model.lights.size() * f.model.pixels();
    r.fit_psnr = f.model.stats.psnr_db;
    r.basis_sheet = "basis.png";
    write_contact_sheet(run.out / r.basis_sheet, basis_contact_sheet(f.model, 8, 8));
    run.end(fmt::format("ranks ({}, {}{}), fit PSNR {:.2f} dB", r.view_rank, r.light_rank,
                        r.pixel_rank ? fmt::format(", pixel {}", r.pixel_rank) : "", r.fit_psnr));
    return f;
}

/// One point of the rank sweep: a model of ranks (rv, rl) fitted to the completed tensor
/// (the reported model itself at its ranks) scored on both sets against PCA.
RankPoint sweep_point(const Run& run, const Fitted& f, int rv, int rl,
                      const EvaluationOptions& eo) {
    RankPoint p;
    p.view_rank = rv;
    p.light_rank = rl;
    // A pixel-truncated reported model is not one of the sweep's whole-basis points.
    p.chosen = rv == run.r.view_rank && rl == run.r.light_rank && run.r.pixel_rank == 0;
    const Evaluation* ce = &run.r.captured_eval;
    const Evaluation* he = &run.r.heldout_eval;
    Evaluation ce_k, he_k;
    if (!p.chosen) {
        DataTensor D = f.completed;
        TuckerOptions to;
        to.ranks = TuckerRanks{rv, rl, 0};
        to.energy = run.o.energy;
        const TensorTexture m = fit_tensor_texture(D, f.train.views, f.train.lights, to);
        ce = &(ce_k = evaluate_model(m, f.train, &f.train, eo));
        he = &(he_k = evaluate_model(m, f.test, &f.train, eo));
    }
    p.stored_values = ce->methods[0].stored_values;
    p.pca_components = ce->pca_components;
    p.captured_psnr = ce->methods[0].psnr_db;
    p.pca_captured_psnr = ce->methods[1].psnr_db;
    p.heldout_psnr = he->methods[0].psnr_db;
    p.pca_heldout_psnr = he->methods[1].psnr_db;
    return p;
}

/// 5. Evaluate the chosen model and a rank sweep on the captured and held-out sets.
void evaluate(Run& run, const Fitted& f) {
    PipelineReport& r = run.r;
    run.begin("evaluate");
    // The PCA baseline's image Gram is the same for every evaluation against `train`.
    EvaluationOptions eo;
    eo.pca_cache = make_pca_cache();
    r.captured_eval = evaluate_model(f.model, f.train, &f.train, eo);
    r.heldout_eval = evaluate_model(f.model, f.test, &f.train, eo);
    for (auto [rv, rl] : sweep_ranks(f.model.tucker.views, f.model.tucker.lights, r.view_rank,
                                     r.light_rank, run.o.sweep_points)) {
        const RankPoint& p = r.sweep.emplace_back(sweep_point(run, f, rv, rl, eo));
        if (!run.o.quiet)
            std::fprintf(stderr, "  ranks (%d, %d): held-out PSNR %.2f dB (PCA-%d %.2f dB)\n", rv,
                         rl, p.heldout_psnr, p.pca_components, p.pca_heldout_psnr);
    }
    run.end(fmt::format("held-out PSNR {:.2f} dB", r.heldout_eval.methods[0].psnr_db));
}

/// Held-out pairs as images: ground truth, synthesis and the error between them.
void write_heldout_examples(Run& run, const Synthesizer& synth, const Dataset& held) {
    const double peak = run.r.heldout_eval.peak > 0 ? run.r.heldout_eval.peak : 1.0;
    std::vector<const DatasetEntry*> captured;
    for (const auto& e : held.entries)
        if (e.status == SampleStatus::Captured) captured.push_back(&e);
    // Under different lights (as far apart as the held-out set allows), one error scale
    // for all of them, with its legend bar.
    std::vector<Direction> lights, views;
    for (const DatasetEntry* e : captured) {
        lights.push_back(e->light_requested);
        views.push_back(e->view_requested);
    }
    const std::vector<size_t> shown =
        spread_over_lights(lights, views, size_t(std::max(0, run.o.examples)));
    run.r.error_scale = error_scale(peak);
    run.r.error_legend = "error_legend.svg";
    write_file_atomically(run.out / run.r.error_legend, error_legend_svg(run.r.error_scale));
    for (size_t i = 0; i < shown.size(); ++i) {
        const DatasetEntry& e = *captured[shown[i]];
        const Image truth = load_sample_image(held, e);
        const Image img = synth.render(e.view_requested, e.light_requested);
        HeldoutExample ex;
        ex.view = e.view_requested;
        ex.light = e.light_requested;
        ex.psnr_db = psnr_db(peak, image_rmse(img, truth));
        ex.truth_png = fmt::format("heldout_{}_truth.png", i);
        ex.synth_png = fmt::format("heldout_{}_synth.png", i);
        ex.error_png = fmt::format("heldout_{}_error.png", i);
        write_preview_png(run.out / ex.truth_png, truth);
        write_preview_png(run.out / ex.synth_png, img);
        write_png8(run.out / ex.error_png, img.width(), img.height(), 3,
                   error_heatmap(img, truth, run.r.error_scale));
        run.r.examples.push_back(ex);
    }
}

/// The orbit animation: the view circles at 45 degrees, the light turns the other way while
/// rising and falling between 30 and 60 degrees. Frames as PNG and one GIF.
void write_orbit(Run& run, const Synthesizer& synth, const TensorTexture& model) {
    const fs::path dir = run.out / "frames";
    fs::create_directories(dir);
    for (const auto& f : fs::directory_iterator(dir))
        if (f.path().extension() == ".png" && f.path().filename().string().rfind("frame_", 0) == 0)
            fs::remove(f.path());
    std::vector<std::vector<uint8_t>> gif_frames;
    for (int i = 0; i < run.o.frames; ++i) {
        const double t = double(i) / run.o.frames;
        const Direction view = Direction::from_spherical(Degrees(45), Degrees(360 * t));
        const Direction light = Direction::from_spherical(
            Degrees(45 + 15 * std::sin(2 * std::numbers::pi * t)), Degrees(120 - 360 * t));
        const Image img = synth.render(view, light);
        const std::vector<uint8_t> px = to_srgb8(img);
        write_png8(dir / fmt::format("frame_{:03d}.png", i), img.width(), img.height(), 3, px);
        gif_frames.push_back(px);
    }
    write_animated_gif(run.out / "orbit.gif", model.width, model.height, gif_frames, 12);
    run.r.animation = "orbit.gif";
    run.r.frames_dir = "frames";
    run.r.frames = run.o.frames;
}

/// The model mapped on a cylinder (the seed's corn cob), camera and light orbiting.
AnimateResult write_cylinder(Run& run) {
    AnimateOptions ao;
    ao.model = run.out / "model.ttex";
    ao.out = run.out / "cylinder";
    ao.shape = "cylinder";
    ao.frames = run.o.frames;
    ao.orbit = "both";
    ao.width = 480;
    ao.height = 360;
    ao.quiet = true;
    AnimateResult shape = run_animate(ao);
    run.r.shape = ao.shape;
    run.r.shape_frames_dir = "cylinder";
    run.r.shape_animation = fs::relative(shape.gif, run.out).string();
    return shape;
}

/// 6. Synthesis: held-out examples, the orbit animation and the model on a cylinder.
void synthesize(Run& run, const TensorTexture& model, const Dataset& held) {
    run.begin("synthesize");
    const Synthesizer synth(model);
    write_heldout_examples(run, synth, held);
    write_orbit(run, synth, model);
    const AnimateResult shape = write_cylinder(run);
    run.end(fmt::format("{} held-out examples, {} frames, {} frames on a cylinder",
                        run.r.examples.size(), run.o.frames, shape.frames.size()));
}

}  // namespace

PipelineReport run_pipeline(const PipelineOptions& o) {
    check_options(o);
    Run run(o);
    fs::create_directories(run.out);
    remove_stale_temporaries(run.out);  // a killed run's model, report or animation writes
    const Schedule schedule = plan(run);
    const Captured captured = capture(run, schedule);
    const Dataset held = render_heldout(run, schedule.sampling, *captured.camera);
    const Fitted fitted = fit(run, captured.dataset, held);
    evaluate(run, fitted);
    synthesize(run, fitted.model, held);
    write_report(run.out, run.r);
    return std::move(run.r);
}

}  // namespace btf
