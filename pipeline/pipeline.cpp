// btf pipeline: plan → capture (simulated GRBL board on a pty, simulated camera) → fit →
// evaluate (captured and held-out, with baselines) → synthesize an orbit → report.
#include "pipeline/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <set>
#include <unistd.h>

#include "acquisition/capture_runner.h"
#include "acquisition/grbl_capture_rig.h"
#include "acquisition/simulated_camera.h"
#include "pipeline/animate.h"
#include "pipeline/animation.h"
#include "pipeline/svg_chart.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "fitting/basis_sheet.h"
#include "fitting/dataset_tensor.h"
#include "fitting/evaluation.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"
#include "rig/grbl_simulator.h"
#include "rig/schedule.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Stage announcements and timings.
class Stages {
  public:
    Stages(bool quiet, std::vector<StageTime>& out) : quiet_(quiet), out_(out) {}
    void begin(const std::string& name) {
        name_ = name;
        t0_ = Clock::now();
        if (!quiet_) std::fprintf(stderr, "btf pipeline: %s ...\n", name.c_str());
    }
    void end(const std::string& summary = {}) {
        const double s = seconds_since(t0_);
        out_.push_back({name_, s});
        if (!quiet_)
            std::fprintf(stderr, "btf pipeline: %s done in %.1f s%s%s\n", name_.c_str(), s,
                         summary.empty() ? "" : ": ", summary.c_str());
    }

  private:
    bool quiet_;
    std::vector<StageTime>& out_;
    std::string name_;
    Clock::time_point t0_;
};

/// Removes a dataset folder an earlier run left (only one that is a dataset, or empty).
void clear_dataset_dir(const fs::path& dir) {
    if (!fs::exists(dir)) return;
    if (!fs::is_directory(dir) || (!fs::is_empty(dir) && !fs::exists(dir / "dataset.yaml")))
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

/// Distinct elevations (degrees, ascending) of a set of directions.
std::vector<double> ring_elevations(const std::vector<SampleDirection>& dirs) {
    std::vector<double> t;
    for (const auto& d : dirs) {
        const double th = d.direction.theta_deg().value;
        if (std::none_of(t.begin(), t.end(), [&](double x) { return std::abs(x - th) < 0.5; }))
            t.push_back(th);
    }
    std::sort(t.begin(), t.end());
    return t;
}

std::vector<Ring> between_rings(const std::vector<SampleDirection>& dirs, int count,
                                double phase) {
    const std::vector<double> t = ring_elevations(dirs);
    std::vector<Ring> rings;
    for (size_t i = 0; i + 1 < t.size(); ++i)
        rings.push_back({Degrees((t[i] + t[i + 1]) / 2), count,
                         Degrees(phase + 360.0 / count * 0.37 * double(i))});
    if (rings.empty())  // a single ring: halfway up to it
        rings.push_back({Degrees(std::max(5.0, t.empty() ? 30.0 : t[0] / 2)), count,
                         Degrees(phase)});
    return rings;
}

/// Box-filtered tile of an image, 8-bit sRGB.
void draw_tile(std::vector<uint8_t>& sheet, int sheet_w, int x0, int y0, int tw, int th,
               const Image& img) {
    Image tile(tw, th, 3);
    for (int y = 0; y < th; ++y)
        for (int x = 0; x < tw; ++x) {
            const int ax = x * img.width() / tw, bx = std::max(ax + 1, (x + 1) * img.width() / tw);
            const int ay = y * img.height() / th,
                      by = std::max(ay + 1, (y + 1) * img.height() / th);
            for (int c = 0; c < 3; ++c) {
                double sum = 0;
                for (int yy = ay; yy < by; ++yy)
                    for (int xx = ax; xx < bx; ++xx) sum += img.at(xx, yy, std::min(c, img.channels() - 1));
                tile.at(x, y, c) = float(sum / double((bx - ax) * (by - ay)));
            }
        }
    const std::vector<uint8_t> px = to_srgb8(tile);
    for (int y = 0; y < th; ++y)
        std::copy_n(px.data() + size_t(y) * size_t(tw) * 3, size_t(tw) * 3,
                    sheet.data() + (size_t(y0 + y) * size_t(sheet_w) + size_t(x0)) * 3);
}

/// Contact sheet of the captures: views down, lights across; uncaptured tiles dark grey.
void write_capture_sheet(const fs::path& path, const Dataset& d) {
    const int lights = int(d.sampling.lights.size()), views = int(d.sampling.views.size());
    const int tw = std::clamp(1200 / std::max(1, lights), 8, 64);
    const int th = std::max(1, tw * d.height / std::max(1, d.width));
    const int gap = 2;
    const int w = lights * (tw + gap) + gap, h = views * (th + gap) + gap;
    std::vector<uint8_t> sheet(size_t(w) * size_t(h) * 3, 255);
    for (int v = 0; v < views; ++v)
        for (int l = 0; l < lights; ++l) {
            const int x0 = gap + l * (tw + gap), y0 = gap + v * (th + gap);
            const DatasetEntry* e = d.find(v, l);
            if (e && e->status == SampleStatus::Captured) {
                draw_tile(sheet, w, x0, y0, tw, th, load_sample_image(d, *e));
            } else {
                for (int y = 0; y < th; ++y)
                    for (int x = 0; x < tw * 3; ++x)
                        sheet[(size_t(y0 + y) * size_t(w) + size_t(x0)) * 3 + size_t(x)] = 64;
            }
        }
    write_png8(path, w, h, 3, sheet);
}

/// |synthesis − truth| averaged over channels, as a heat map scaled so `scale` is white.
std::vector<uint8_t> error_heatmap(const Image& a, const Image& b, double scale) {
    std::vector<uint8_t> out(a.pixel_count() * 3);
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            double e = 0;
            for (int c = 0; c < a.channels(); ++c) e += std::abs(a.at(x, y, c) - b.at(x, y, c));
            const double t = std::clamp(e / a.channels() / scale, 0.0, 1.0);
            // black → red → yellow → white
            const double r = std::clamp(3 * t, 0.0, 1.0), g = std::clamp(3 * t - 1, 0.0, 1.0),
                         bl = std::clamp(3 * t - 2, 0.0, 1.0);
            uint8_t* p = out.data() + (size_t(y) * size_t(a.width()) + size_t(x)) * 3;
            p[0] = uint8_t(std::lround(255 * r));
            p[1] = uint8_t(std::lround(255 * g));
            p[2] = uint8_t(std::lround(255 * bl));
        }
    return out;
}

double image_rmse(const Image& a, const Image& b) {
    double s = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        const double d = double(a.data()[i]) - double(b.data()[i]);
        s += d * d;
    }
    return std::sqrt(s / double(std::max<size_t>(1, a.size())));
}

/// The rank pairs of the sweep: fractions of the full ranks plus the chosen one.
std::vector<std::pair<int, int>> sweep_ranks(int views, int lights, int rv, int rl, int points) {
    std::set<std::pair<int, int>> set{{rv, rl}};
    // Fractions of the full ranks from 0.15 to 1, evenly spaced.
    for (int i = 0; i < points; ++i) {
        const double f = points == 1 ? 1.0 : 0.15 + 0.85 * double(i) / double(points - 1);
        set.insert({std::max(1, int(std::lround(views * f))), std::max(1, int(std::lround(lights * f)))});
    }
    std::vector<std::pair<int, int>> out(set.begin(), set.end());
    std::sort(out.begin(), out.end(), [](auto a, auto b) { return a.first * a.second < b.first * b.second; });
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
    *mode = fmt::format("simulated GRBL board{} ({}) on a pseudo-terminal at time scale {:.0f}x, "
                        "simulated camera",
                        boards.size() > 1 ? "s" : "", fmt::join(where, ", "), scale);
    return run_capture(d, steps, camera, &conn, o);
}

}  // namespace

Sampling heldout_sampling(const Sampling& s) {
    Sampling h;
    h.name = "heldout";
    const int vc = 3, lc = 2;
    Sampling rings = make_ring_sampling("heldout", between_rings(s.views, vc, 17),
                                        between_rings(s.lights, lc, 41));
    // At most 4 view rings and 3 light rings: a small, fast-to-render set.
    auto limit = [](std::vector<SampleDirection> v, size_t n) {
        if (v.size() > n) {
            std::vector<SampleDirection> out;
            for (size_t i = 0; i < n; ++i) out.push_back(v[i * v.size() / n]);
            v = std::move(out);
        }
        for (size_t i = 0; i < v.size(); ++i) v[i].id = int(i);
        return v;
    };
    h.views = limit(rings.views, 4 * vc);
    h.lights = limit(rings.lights, 3 * lc);
    return h;
}

PipelineReport run_pipeline(const PipelineOptions& o) {
    if (o.size < 8) throw InputError("--size", fmt::format("{}: at least 8 texels", o.size));
    if (o.time_scale < 0)
        throw InputError("--time-scale", fmt::format("{}: must be positive (0: automatic)", o.time_scale));
    if (o.frames < 2) throw InputError("--frames", fmt::format("{}: at least 2", o.frames));
    if (o.sweep_points < 1)
        throw InputError("--sweep", fmt::format("{}: at least 1", o.sweep_points));
    if (o.completion_fits < 1)
        throw InputError("--completion-fits", fmt::format("{}: at least 1", o.completion_fits));
    PipelineReport r;
    Stages stages(o.quiet, r.stages);
    const fs::path out = o.out;
    fs::create_directories(out);
    r.surface = o.surface;
    r.seed = o.seed;
    r.spp = o.spp;
    r.energy = o.energy;

    // 1. Plan.
    stages.begin("plan");
    const RigModel rig = load_rig(o.rig);
    const Sampling sampling = load_sampling(o.sampling);
    PlanOptions po;
    po.seed = o.seed;
    const Schedule schedule = plan_schedule(rig, sampling, po);
    po.order = PlanOrder::Naive;
    const Schedule naive = plan_schedule(rig, sampling, po);
    write_schedule(out / "schedule.yaml", schedule);
    const double x_max = std::max(schedule.total_s, naive.total_s);
    write_file_atomically(out / "schedule_plot.svg",
                          chart_svg(schedule_chart(schedule, "Optimized order: axes over time", x_max)));
    write_file_atomically(out / "schedule_naive_plot.svg",
                          chart_svg(schedule_chart(naive, "Naive order (view by view): axes over time", x_max)));
    r.schedule_plot = "schedule_plot.svg";
    r.schedule_naive_plot = "schedule_naive_plot.svg";
    r.sampling = sampling.name;
    r.rig = rig.name;
    r.pairs = sampling.pair_count();
    r.scheduled = schedule.steps.size();
    r.excluded = schedule.excluded.size();
    r.optimized_s = schedule.total_s;
    r.naive_s = naive.total_s;
    stages.end(fmt::format("{} steps, {} excluded, {} (naive order {})", r.scheduled, r.excluded,
                           format_hms(schedule.total_s), format_hms(naive.total_s)));

    // 2. Capture.
    stages.begin(o.no_rig ? "capture (render-only)" : "capture (simulated rig)");
    RenderOptions ro;
    ro.size = o.size;
    ro.spp = o.spp;
    SimulatedCamera camera(o.surface, ro);
    const fs::path data_dir = out / "dataset";
    clear_dataset_dir(data_dir);
    Dataset base = make_dataset(data_dir, sampling, o.no_rig ? "none (render-only)" : rig.name,
                                camera.description(), o.seed, camera.width(), camera.height(), 3);
    if (!o.no_rig)
        for (const auto& x : schedule.excluded)
            for (auto& e : base.entries)
                if (e.view == x.view && e.light == x.light) e.status = SampleStatus::Excluded;
    Dataset dataset = open_capture_dataset(std::move(base), false, {});
    CaptureReport cap;
    if (o.no_rig) {
        r.capture_mode = "render-only (no rig), simulated camera";
        cap = run_capture(dataset, {}, camera, nullptr, [&] {
            CaptureOptions co;
            co.quiet = o.quiet;
            return co;
        }());
    } else {
        r.time_scale = o.time_scale > 0 ? o.time_scale
                                        : std::max(1.0, std::ceil(schedule.total_s / o.motion_target_s));
        cap = capture_on_rig(dataset, schedule, camera, r.time_scale, o.quiet, &r.capture_mode);
    }
    dataset = read_dataset(data_dir);
    r.captured = dataset.count(SampleStatus::Captured);
    r.missing = dataset.count(SampleStatus::Missing);
    r.width = dataset.width;
    r.height = dataset.height;
    write_capture_sheet(out / "captures.png", dataset);
    r.contact_sheet = "captures.png";
    stages.end(fmt::format("{} captured, {} missing, {} excluded", r.captured, r.missing,
                           dataset.count(SampleStatus::Excluded)));

    // 3. Held-out directions, rendered fresh (between the samples).
    stages.begin("render held-out directions");
    const Sampling held_s = heldout_sampling(sampling);
    const fs::path held_dir = out / "heldout";
    clear_dataset_dir(held_dir);
    Dataset held_base = make_dataset(held_dir, held_s, "none (render-only)", camera.description(),
                                     o.seed ^ 0x5eedull, camera.width(), camera.height(), 3);
    Dataset held = open_capture_dataset(std::move(held_base), false, {});
    {
        CaptureOptions co;
        co.quiet = true;
        run_capture(held, {}, camera, nullptr, co);
    }
    held = read_dataset(held_dir);
    r.heldout_pairs = held.count(SampleStatus::Captured);
    stages.end(fmt::format("{} views x {} lights", held_s.views.size(), held_s.lights.size()));

    // 4. Fit (ranks by energy).
    stages.begin("fit");
    const DatasetTensor train = load_dataset_tensor(dataset, o.quiet);
    const DatasetTensor test = load_dataset_tensor(held, true);
    // The sweep's models are fitted to the tensor as the reported model completed it (all
    // samples present): one ST-HOSVD each instead of a completion loop each.
    DataTensor completed = train.tensor;
    auto fit = [&](DataTensor D, std::optional<TuckerRanks> ranks) {
        TuckerOptions to;
        to.ranks = ranks;
        to.energy = o.energy;
        return fit_tensor_texture(D, train.views, train.lights, to);
    };
    const TensorTexture model = [&] {
        TuckerOptions to;
        to.energy = o.energy;
        to.completion_max_iterations = o.completion_fits;
        return fit_tensor_texture(completed, train.views, train.lights, to);
    }();
    for (int v = 0; v < completed.views(); ++v)
        for (int l = 0; l < completed.lights(); ++l) completed.set_present(v, l, true);
    write_ttex(out / "model.ttex", model);
    r.view_rank = model.tucker.view_rank();
    r.light_rank = model.tucker.light_rank();
    r.pixel_rank = model.tucker.pixel_rank();
    r.stored_values = model.tucker.stored_values();
    r.raw_values = model.views.size() * model.lights.size() * model.pixels();
    r.fit_psnr = model.stats.psnr_db;
    write_contact_sheet(out / "basis.png", basis_contact_sheet(model, 8, 8));
    r.basis_sheet = "basis.png";
    stages.end(fmt::format("ranks ({}, {}), fit PSNR {:.2f} dB", r.view_rank, r.light_rank, r.fit_psnr));

    // 5. Evaluate: the chosen model and a rank sweep, on the captured and held-out sets.
    stages.begin("evaluate");
    // The PCA baseline's image Gram is the same for every evaluation against `train`.
    EvaluationOptions eo;
    eo.pca_cache = make_pca_cache();
    r.captured_eval = evaluate_model(model, train, &train, eo);
    r.heldout_eval = evaluate_model(model, test, &train, eo);
    const auto ranks = sweep_ranks(model.tucker.views, model.tucker.lights, r.view_rank, r.light_rank,
                                  o.sweep_points);
    for (auto [rv, rl] : ranks) {
        RankPoint p;
        p.view_rank = rv;
        p.light_rank = rl;
        p.chosen = rv == r.view_rank && rl == r.light_rank;
        const Evaluation* ce = &r.captured_eval;
        const Evaluation* he = &r.heldout_eval;
        Evaluation ce_k, he_k;
        if (!p.chosen) {
            const TensorTexture m = fit(completed, TuckerRanks{rv, rl, 0});
            ce_k = evaluate_model(m, train, &train, eo);
            he_k = evaluate_model(m, test, &train, eo);
            ce = &ce_k;
            he = &he_k;
        }
        p.stored_values = ce->methods[0].stored_values;
        p.pca_components = ce->pca_components;
        p.captured_psnr = ce->methods[0].psnr_db;
        p.pca_captured_psnr = ce->methods[1].psnr_db;
        p.heldout_psnr = he->methods[0].psnr_db;
        p.pca_heldout_psnr = he->methods[1].psnr_db;
        r.sweep.push_back(p);
        if (!o.quiet)
            std::fprintf(stderr, "  ranks (%d, %d): held-out PSNR %.2f dB (PCA-%d %.2f dB)\n", rv,
                         rl, p.heldout_psnr, p.pca_components, p.pca_heldout_psnr);
    }
    stages.end(fmt::format("held-out PSNR {:.2f} dB", r.heldout_eval.methods[0].psnr_db));

    // 6. Synthesis: held-out examples and the orbit animation.
    stages.begin("synthesize");
    const Synthesizer synth(model);
    const double peak = r.heldout_eval.peak > 0 ? r.heldout_eval.peak : 1.0;
    std::vector<const DatasetEntry*> captured_held;
    for (const auto& e : held.entries)
        if (e.status == SampleStatus::Captured) captured_held.push_back(&e);
    const int n_examples = std::min<int>(o.examples, int(captured_held.size()));
    for (int i = 0; i < n_examples; ++i) {
        const DatasetEntry& e = *captured_held[size_t(i) * captured_held.size() / size_t(n_examples)];
        const Image truth = load_sample_image(held, e);
        const Image img = synth.render(e.view_requested, e.light_requested);
        HeldoutExample ex;
        ex.view = e.view_requested;
        ex.light = e.light_requested;
        ex.psnr_db = psnr_db(peak, image_rmse(img, truth));
        ex.truth_png = fmt::format("heldout_{}_truth.png", i);
        ex.synth_png = fmt::format("heldout_{}_synth.png", i);
        ex.error_png = fmt::format("heldout_{}_error.png", i);
        write_preview_png(out / ex.truth_png, truth);
        write_preview_png(out / ex.synth_png, img);
        write_png8(out / ex.error_png, img.width(), img.height(), 3,
                   error_heatmap(img, truth, 0.25 * peak));
        r.examples.push_back(ex);
    }
    const fs::path frames_dir = out / "frames";
    fs::create_directories(frames_dir);
    for (const auto& f : fs::directory_iterator(frames_dir))
        if (f.path().extension() == ".png" && f.path().filename().string().rfind("frame_", 0) == 0)
            fs::remove(f.path());
    std::vector<std::vector<uint8_t>> gif_frames;
    for (int i = 0; i < o.frames; ++i) {
        const double t = double(i) / o.frames;
        const Direction view = Direction::from_spherical(Degrees(45), Degrees(360 * t));
        const Direction light = Direction::from_spherical(
            Degrees(45 + 15 * std::sin(2 * std::numbers::pi * t)), Degrees(120 - 360 * t));
        const Image img = synth.render(view, light);
        const std::vector<uint8_t> px = to_srgb8(img);
        write_png8(frames_dir / fmt::format("frame_{:03d}.png", i), img.width(), img.height(), 3, px);
        gif_frames.push_back(px);
    }
    write_animated_gif(out / "orbit.gif", model.width, model.height, gif_frames, 12);
    r.animation = "orbit.gif";
    r.frames_dir = "frames";
    r.frames = o.frames;
    // The model mapped on a cylinder (the seed's corn cob), camera and light orbiting.
    AnimateOptions ao;
    ao.model = out / "model.ttex";
    ao.out = out / "cylinder";
    ao.shape = "cylinder";
    ao.frames = o.frames;
    ao.orbit = "both";
    ao.size = "480x360";
    ao.quiet = true;
    const AnimateResult shape = run_animate(ao);
    r.shape = ao.shape;
    r.shape_frames_dir = "cylinder";
    r.shape_animation = fs::relative(shape.gif, out).string();
    stages.end(fmt::format("{} held-out examples, {} frames, {} frames on a cylinder", n_examples,
                           o.frames, shape.frames.size()));

    // 7. Report.
    write_report(out, r);
    return r;
}

}  // namespace btf
