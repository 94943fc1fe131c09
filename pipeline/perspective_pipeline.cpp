#include "pipeline/perspective_pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "acquisition/calibration.h"
#include "acquisition/capture_runner.h"
#include "acquisition/perspective_camera.h"
#include "acquisition/simulated_camera.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "core/sampling.h"
#include "dataset/dataset.h"
#include "fitting/dataset_tensor.h"
#include "fitting/evaluation.h"
#include "fitting/tensor_texture.h"
#include "rig/rig_model.h"
#include "simulator/random.h"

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

    // 1. Calibrate from simulated board images; the captures are processed with the result.
    say(o.quiet, fmt::format("calibrating from {} simulated ChArUco views", o.calibration_views));
    const CharucoSpec board{7, 5, 20, 14};
    std::vector<Image> boards = calibration_views(truth_camera, board, o.calibration_views, o.seed);
    std::vector<std::string> names;
    for (size_t i = 0; i < boards.size(); ++i) names.push_back(fmt::format("board {}", i));
    CalibrationResult cal = calibrate_charuco(boards, names, board);
    CameraModel calibrated = truth_camera;
    calibrated.intrinsics = cal.intrinsics;
    calibrated.calibration_rms_px = cal.rms_px;
    calibrated.calibration_views = int(cal.used.size());
    save_camera_model(o.out / "camera.yaml", calibrated);
    r.calibration_rms_px = cal.rms_px;
    r.focal_error_percent = 100 * (cal.intrinsics.fx / truth_camera.intrinsics.fx - 1);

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

    // Measured directions against the truth.
    std::vector<MeasuredSample> m = persp.measurements();
    double sum = 0;
    for (const MeasuredSample& s : m) {
        double ev = s.view.angle_to(s.true_view).degrees().value;
        r.max_view_error_deg = std::max(r.max_view_error_deg, ev);
        r.max_light_error_deg =
            std::max(r.max_light_error_deg, s.light.angle_to(s.true_light).degrees().value);
        sum += ev;
    }
    r.mean_view_error_deg = m.empty() ? 0 : sum / double(m.size());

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
    r.perspective_heldout_psnr = evaluate_model(pm, ht, nullptr).methods.at(0).psnr_db;

    // 4. The report: one raw frame with its detection, a rectified capture beside its ideal.
    CaptureRequest req;
    const size_t shown_view = sampling.views.size() > 1 ? 1 : 0;
    req.view_dir = sampling.views[shown_view].direction;
    req.light_dir = sampling.lights.back().direction;
    req.seed = o.seed;
    req.sample_index = shown_view * sampling.lights.size() + sampling.lights.size() - 1;
    CameraPlacement truth;
    std::vector<ExposureFrame> series;
    ProcessedCapture p = persp.capture_processed(req, &truth, &series);
    std::string images;
    if (!series.empty()) {
        const Image& raw = series.back().frame;
        write_png8(o.out / "raw_frame.png", raw.width(), raw.height(), 3,
                   draw_detection(raw, p.pose ? &*p.pose : nullptr, 1.0f));
        images +=
            "<p><img src=\"raw_frame.png\"> raw frame (longest exposure), detected markers and "
            "corners drawn</p>\n";
    }
    if (p.problem.empty()) {
        Image ideal_img = ideal.capture(req);
        RenderOptions ro2 = ro;
        Renderer exact(make_surface(o.surface), ro2);
        Image truth_img = exact.render(truth.truth.view, truth.truth.light, 3);
        write_preview_png(o.out / "rectified.png", p.texture, 2.0f);
        write_preview_png(o.out / "ideal.png", truth_img, 2.0f);
        images +=
            "<p><img src=\"rectified.png\" width=256> <img src=\"ideal.png\" width=256> rectified, "
            "normalised capture beside the ideal render of its true directions</p>\n";
    }
    std::string missing;
    for (const std::string& s : r.missing_reasons) missing += "<li>" + s + "</li>";
    std::string html = fmt::format(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>btfkit perspective camera "
        "path</title></head>"
        "<body><h1>Perspective camera path</h1>\n"
        "<p>surface {}, sampling {}, {} texels, camera {}</p>\n<h2>Calibration</h2>\n"
        "<p>{} of {} ChArUco views, RMS reprojection error {:.3f} px, focal error {:+.3f} %</p>\n"
        "<h2>Captures</h2>\n<p>{} captured, {} missing</p><ul>{}</ul>\n"
        "<p>measured view direction error: mean {:.3f}°, max {:.3f}°; light direction error max "
        "{:.3f}°</p>\n"
        "{}<h2>Fit</h2>\n<p>ranks ({}, {}); held-out PSNR: ideal captures {:.2f} dB, perspective "
        "path {:.2f} dB "
        "(difference {:+.2f} dB)</p>\n</body></html>\n",
        o.surface, o.sampling, o.size, truth_camera.name, cal.used.size(), boards.size(),
        cal.rms_px, r.focal_error_percent, r.captured, r.missing, missing, r.mean_view_error_deg,
        r.max_view_error_deg, r.max_light_error_deg, images, r.view_rank, r.light_rank,
        r.ideal_heldout_psnr, r.perspective_heldout_psnr,
        r.perspective_heldout_psnr - r.ideal_heldout_psnr);
    r.report = o.out / "perspective.html";
    write_file_atomically(r.report, html);
    return r;
}

}  // namespace btf
