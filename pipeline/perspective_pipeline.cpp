#include "pipeline/perspective_pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "acquisition/calibration.h"
#include "acquisition/capture_runner.h"
#include "acquisition/perspective_camera.h"
#include "acquisition/simulated_camera.h"
#include "core/error.h"
#include "core/image_ops.h"
#include "core/sampling.h"
#include "dataset/dataset.h"
#include "fitting/dataset_tensor.h"
#include "fitting/evaluation.h"
#include "fitting/tensor_texture.h"
#include "pipeline/report.h"
#include "rig/rig_model.h"
#include "simulator/random.h"
#include "simulator/renderer.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

Dataset fresh_dataset(const fs::path& dir, const Sampling& s, const std::string& camera,
                      uint64_t seed, int w, int h) {
    fs::remove_all(dir);
    return open_capture_dataset(make_dataset(dir, s, "none (render-only)", camera, seed, w, h, 3),
                                false, {});
}

void say(bool quiet, const std::string& what) {
    if (!quiet) fmt::print(stderr, "perspective: {}\n", what);
}

double peak_of(const Image& img) {
    double peak = 0;
    for (float v : img.values()) peak = std::max(peak, double(std::abs(v)));
    return peak;
}

/// PSNR of `a` against `b` (peak `peak`) over the texels `mask` marks valid.
double psnr_in_mask(const Image& a, const Image& b, const Image& mask, double peak) {
    double se = 0;
    size_t n = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (mask.at(x, y, 0) < 0.5) continue;
            for (int c = 0; c < a.channels(); ++c) {
                const double d = a.at(x, y, c) - b.at(x, y, c);
                se += d * d;
                ++n;
            }
        }
    return n ? psnr_db(peak, std::sqrt(se / double(n))) : 0;
}

}  // namespace

PerspectivePipelineReport run_perspective_pipeline(const PerspectivePipelineOptions& o) {
    if (o.size < 4 || o.size > 1024)
        throw InputError("--size", fmt::format("{} must lie in [4, 1024]", o.size));
    PerspectivePipelineReport r;
    // Every input is read before anything is written.
    const RigModel rig = load_rig("arm4");
    const Sampling sampling = load_sampling(o.sampling);
    const CameraModel truth_camera = load_camera_model(o.camera_model);
    make_surface(o.surface);
    fs::create_directories(o.out);
    std::vector<StageTime> stages;
    auto t0 = std::chrono::steady_clock::now();
    auto stage = [&](const std::string& name) {
        const auto now = std::chrono::steady_clock::now();
        stages.push_back({name, std::chrono::duration<double>(now - t0).count()});
        t0 = now;
    };

    // 1. Calibrate from simulated board images; the captures are processed with the result.
    say(o.quiet, fmt::format("calibrating from {} simulated ChArUco views", o.calibration_views));
    const CalibrationResult cal = calibrate_simulated(truth_camera, o.calibration_views, o.seed);
    save_camera_model(o.out / "camera.yaml", with_calibration(truth_camera, cal));
    r.calibration_rms_px = cal.rms_px;
    r.focal_error_percent = 100 * (cal.intrinsics.fx / truth_camera.intrinsics.fx - 1);
    stage("calibrate the camera");

    // 2. Capture with the perspective camera and ideally.
    PerspectiveSimOptions po;
    po.surface = o.surface;
    po.camera_model = o.camera_model;
    po.processing_model = (o.out / "camera.yaml").string();
    po.size = o.size;
    po.spp = o.spp;
    PerspectiveSimCamera persp(po, rig);
    RenderOptions ro;
    ro.size = o.size;
    ro.spp = 16;
    SimulatedCamera ideal(o.surface, ro);
    CaptureOptions co;
    co.quiet = true;
    co.camera_attempts = 1;
    say(o.quiet, fmt::format("capturing {} pairs with the perspective camera",
                             sampling.views.size() * sampling.lights.size()));
    Dataset pd = fresh_dataset(o.out / "perspective", sampling, persp.description(), o.seed,
                               persp.width(), persp.height());
    run_capture(pd, {}, persp, nullptr, co);
    pd = read_dataset(o.out / "perspective");
    say(o.quiet, "capturing the same pairs ideally");
    Dataset id = fresh_dataset(o.out / "ideal", sampling, ideal.description(), o.seed,
                               ideal.width(), ideal.height());
    run_capture(id, {}, ideal, nullptr, co);
    id = read_dataset(o.out / "ideal");
    const Sampling held_s = heldout_sampling(sampling);
    Dataset hd = fresh_dataset(o.out / "heldout", held_s, ideal.description(), o.seed ^ 0x5eedull,
                               ideal.width(), ideal.height());
    run_capture(hd, {}, ideal, nullptr, co);
    hd = read_dataset(o.out / "heldout");
    r.captured = int(pd.count(SampleStatus::Captured));
    r.missing = int(pd.count(SampleStatus::Missing));
    for (const auto& e : pd.entries)
        if (e.status == SampleStatus::Missing && r.missing_reasons.size() < 5)
            r.missing_reasons.push_back(
                fmt::format("view {} light {}: {}", e.view, e.light, e.reason));

    // Measured directions against the truth, in capture order.
    std::vector<MeasuredSample> m = persp.measurements();
    std::sort(m.begin(), m.end(), [](const MeasuredSample& x, const MeasuredSample& y) {
        return x.sample_index < y.sample_index;
    });
    CameraPathSection cam;
    cam.camera_model = truth_camera.name;
    cam.board_images = size_t(o.calibration_views);  // calibrate_simulated renders one per view
    cam.board_rms_px = cal.per_view_rms_px;
    cam.calibration_rms_px = cal.rms_px;
    cam.focal_error_percent = r.focal_error_percent;
    const Intrinsics& tk = truth_camera.intrinsics;
    cam.aspect_error_percent = 100 * (cal.intrinsics.fy / cal.intrinsics.fx / (tk.fy / tk.fx) - 1);
    cam.principal_point_error_px = std::hypot(cal.intrinsics.cx - tk.cx, cal.intrinsics.cy - tk.cy);
    cam.missing_reasons = r.missing_reasons;
    double sum = 0;
    const Renderer exact(make_surface(o.surface), ro);
    for (const MeasuredSample& s : m) {
        const double ev = s.view.angle_to(s.true_view).degrees().value;
        const double el = s.light.angle_to(s.true_light).degrees().value;
        r.max_view_error_deg = std::max(r.max_view_error_deg, ev);
        r.max_light_error_deg = std::max(r.max_light_error_deg, el);
        sum += ev;
        MeasuredDirection d{s.true_view,
                            ev,
                            el,
                            s.view.angle_to(s.commanded_view).degrees().value,
                            s.light.angle_to(s.commanded_light).degrees().value,
                            0};
        if (s.sample_index < pd.entries.size()) {
            // The stored capture (texels the warp did not cover are stored as 0).
            const DatasetEntry& e = pd.entries[s.sample_index];
            const Image stored = load_sample_image(pd, e);
            const Image ideal_img = exact.render(s.true_view, s.true_light, 3);
            Image covered(stored.width(), stored.height(), 1);
            for (int y = 0; y < stored.height(); ++y)
                for (int x = 0; x < stored.width(); ++x)
                    for (int c = 0; c < stored.channels(); ++c)
                        if (stored.at(x, y, c) != 0) covered.at(x, y, 0) = 1;
            d.rectified_psnr_db = psnr_in_mask(stored, ideal_img, covered, peak_of(ideal_img));
        }
        cam.directions.push_back(d);
    }
    r.mean_view_error_deg = m.empty() ? 0 : sum / double(m.size());
    stage("capture (perspective, ideal, held-out)");

    // 3. Fit both at the same ranks and score on the held-out ideal renders.
    say(o.quiet, "fitting and evaluating");
    DatasetTensor it = load_dataset_tensor(id, true), pt = load_dataset_tensor(pd, true),
                  ht = load_dataset_tensor(hd, true);
    TuckerOptions to;
    to.energy = o.energy;
    if (o.view_rank > 0 && o.light_rank > 0) to.ranks = TuckerRanks{o.view_rank, o.light_rank, 0};
    TensorTexture im = fit_tensor_texture(it.tensor, it.views, it.lights, to);
    to.ranks = TuckerRanks{im.tucker.view_rank(), im.tucker.light_rank(), 0};
    TensorTexture pm = fit_tensor_texture(pt.tensor, pt.views, pt.lights, to);
    r.view_rank = im.tucker.view_rank();
    r.light_rank = im.tucker.light_rank();
    r.ideal_heldout_psnr = evaluate_model(im, ht, nullptr).methods.at(0).psnr_db;
    PipelineReport page;
    page.heldout_eval = evaluate_model(pm, ht, &pt);
    page.captured_eval = evaluate_model(pm, pt, &pt);
    page.heldout_pairs = held_s.views.size() * held_s.lights.size();
    r.perspective_heldout_psnr = page.heldout_eval.methods.at(0).psnr_db;
    cam.ideal_heldout_psnr = r.ideal_heldout_psnr;
    cam.perspective_heldout_psnr = r.perspective_heldout_psnr;
    stage("fit and evaluate");

    // 4. One sample shown: its raw frame with the detection, the rectified result beside the
    // ideal render of its true directions, and their error.
    CaptureRequest req;
    const size_t shown_view = sampling.views.size() > 1 ? 1 : 0;
    req.view_dir = sampling.views[shown_view].direction;
    req.light_dir = sampling.lights.back().direction;
    req.seed = o.seed;
    req.sample_index = shown_view * sampling.lights.size() + sampling.lights.size() - 1;
    CameraPlacement truth;
    std::vector<ExposureFrame> series;
    ProcessedCapture p = persp.capture_processed(req, &truth, &series);
    cam.shown_view = truth.truth.view;
    cam.shown_light = truth.truth.light;
    cam.shown_problem = p.problem;
    if (!series.empty()) {
        const Image& raw = series.back().frame;
        cam.raw_frame_png = "camera_raw_frame.png";
        write_png8(o.out / cam.raw_frame_png, raw.width(), raw.height(), 3,
                   draw_detection(raw, p.pose ? &*p.pose : nullptr, 1.0f));
    }
    if (p.problem.empty()) {
        const Image truth_img = exact.render(truth.truth.view, truth.truth.light, 3);
        const double peak = peak_of(truth_img);
        cam.rectified_psnr_db = psnr_in_mask(p.texture, truth_img, p.mask, peak);
        cam.rectified_png = "camera_rectified.png";
        cam.ideal_png = "camera_ideal.png";
        cam.error_png = "camera_error.png";
        write_preview_png(o.out / cam.rectified_png, p.texture, 2.0f);
        write_preview_png(o.out / cam.ideal_png, truth_img, 2.0f);
        write_png8(o.out / cam.error_png, truth_img.width(), truth_img.height(), 3,
                   error_heatmap(p.texture, truth_img, 0.25 * peak));
    }
    stage("report images");

    // 5. The pipeline's report, with the camera path's section.
    page.surface = o.surface;
    page.sampling = sampling.name;
    page.rig = rig.name;
    page.capture_mode =
        fmt::format("simulated real camera ({}), processed with the calibrated model camera.yaml",
                    truth_camera.name);
    page.width = page.height = o.size;
    page.spp = o.spp;
    page.seed = o.seed;
    page.pairs = sampling.views.size() * sampling.lights.size();
    page.captured = size_t(r.captured);
    page.missing = size_t(r.missing);
    page.view_rank = r.view_rank;
    page.light_rank = r.light_rank;
    page.stages = std::move(stages);
    page.camera_path = std::move(cam);
    r.report = write_report(o.out, page);
    return r;
}

}  // namespace btf
