// How well the plate's pose measures the view, sample by sample, on the hardest views of
// the pipeline's capture (tensortextures-777 of corn, the camera processed with the model
// calibrated as `btf pipeline --camera perspective` does): the pole and the 75 degree ring
// by default. `render DIR [THETA...]` renders those samples' HDR-merged frames once into
// DIR (with the truth; --sampling picks another sampling); `measure DIR` estimates the pose
// of each again and prints per sample the view error against the true pose (the aligned
// pose's, and the ChArUco corners' alone, or with --true-k the aligned pose's with the true
// intrinsics), the corners and edge pixels used, the view's sigma and the time, and per ring
// the mean and max.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "acquisition/calibration.h"
#include "acquisition/perspective_camera.h"
#include "core/sampling.h"
#include "rig/rig_model.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

int render(const fs::path& dir, const std::string& sampling, std::vector<double> thetas) {
    fs::create_directories(dir);
    const CameraModel truth = load_camera_model("default");
    const CalibrationResult cal = calibrate_simulated(truth, 10, 1);
    save_camera_model(dir / "camera.yaml", with_calibration(truth, cal));
    PerspectiveSimOptions po;
    po.surface = "corn:size=64";
    po.size = 32;
    po.spp = 4;
    po.processing_model = (dir / "camera.yaml").string();
    PerspectiveSimCamera cam(po, load_rig("arm4"));
    const Sampling s = load_sampling(sampling);
    std::ofstream list(dir / "samples.txt");
    for (size_t v = 0; v < s.views.size(); ++v) {
        const double th = s.views[v].direction.theta_deg().value;
        if (std::none_of(thetas.begin(), thetas.end(),
                         [&](double t) { return std::abs(t - th) < 0.5; }))
            continue;
        for (size_t l = 0; l < s.lights.size(); ++l) {
            CaptureRequest r;
            r.view = int(v);
            r.light = int(l);
            r.view_dir = s.views[v].direction;
            r.light_dir = s.lights[l].direction;
            r.seed = 1;
            r.sample_index = v * s.lights.size() + l;
            CameraPlacement truth_pl;
            ProcessedCapture p = cam.capture_processed(r, &truth_pl);
            const std::string name = fmt::format("s{:03d}.exr", r.sample_index);
            write_image(dir / name, p.hdr.radiance, {}, {PixelFormat::Float, "zip"});
            const Direction& tv = truth_pl.truth.view;
            list << fmt::format("{} {} {:.3f} {:.3f} {:.17g} {:.17g} {:.17g} {}\n", name,
                                r.sample_index, th, s.lights[l].direction.theta_deg().value, tv.x(),
                                tv.y(), tv.z(), p.problem.empty() ? "ok" : "missing");
            fmt::print("{} view {} light {}: {}\n", name, v, l,
                       p.problem.empty()
                           ? fmt::format("{:.3f} deg", p.view.angle_to(tv).degrees().value)
                           : p.problem);
        }
    }
    return 0;
}

int measure(const fs::path& dir, bool true_k) {
    const CameraModel calibrated = load_camera_model((dir / "camera.yaml").string());
    const CameraModel truth = load_camera_model("default");
    const SamplePlate plate = make_sample_plate();
    std::ifstream list(dir / "samples.txt");
    std::string name, status;
    uint64_t index = 0;
    double th = 0, lth = 0, x = 0, y = 0, z = 0;
    struct Ring {
        int n = 0, missing = 0;
        double sum = 0, max = 0, sum_true = 0, max_true = 0;
    };
    std::map<double, Ring> rings;
    const SensorRays lens(calibrated.intrinsics), true_lens(truth.intrinsics);
    while (list >> name >> index >> th >> lth >> x >> y >> z >> status) {
        const Image frame = read_image(dir / name);
        const Direction tv(x, y, z);
        const auto t0 = std::chrono::steady_clock::now();
        PoseResult a = estimate_plate_pose(frame, plate, lens);
        const auto t1 = std::chrono::steady_clock::now();
        PoseOptions corners_only;
        corners_only.align = false;
        PoseResult b = estimate_plate_pose(frame, plate, lens, corners_only);
        const auto t2 = std::chrono::steady_clock::now();
        if (true_k) b = estimate_plate_pose(frame, plate, true_lens);
        const double ms_aligned = std::chrono::duration<double, std::milli>(t1 - t0).count(),
                     ms_corners = std::chrono::duration<double, std::milli>(t2 - t1).count();
        Ring& ring = rings[th];
        auto err = [&](const PoseResult& p) {
            return p.pose ? p.pose->view().angle_to(tv).degrees().value : -1.0;
        };
        const double ea = err(a), eb = err(b);
        if (!a.pose) {
            ++ring.missing;
        } else {
            ++ring.n;
            ring.sum += ea;
            ring.max = std::max(ring.max, ea);
            ring.sum_true += std::max(eb, 0.0);
            ring.max_true = std::max(ring.max_true, eb);
        }
        fmt::print(
            "{} view theta {:4.1f} light theta {:4.1f} phi {:6.1f}: err {:6.3f} (corners {:6.3f}) "
            "corners {:2d} markers {:2d} rms {:.3f} aligned {} it {} res {:.4f} sigma {:.3f} "
            "({:.0f} ms, corners alone {:.0f} ms) {}\n",
            name, th, lth, tv.phi_deg().value, ea, eb, a.pose ? int(a.pose->corners_px.size()) : 0,
            a.pose ? int(a.pose->marker_ids.size()) : 0, a.pose ? a.pose->reprojection_rms_px : 0.0,
            a.pose ? a.pose->aligned_pixels : 0, a.pose ? a.pose->alignment_iterations : 0,
            a.pose ? a.pose->alignment_residual : 0.0, a.pose ? a.pose->view_sigma_deg : 0.0,
            ms_aligned, ms_corners, a.pose ? "" : a.problem);
    }
    for (const auto& [t, r] : rings)
        fmt::print(
            "ring {:4.1f}: {} measured, {} missing; view err mean {:.3f} max {:.3f} (corners "
            "alone: "
            "mean {:.3f} max {:.3f})\n",
            t, r.n, r.missing, r.n ? r.sum / r.n : 0, r.max, r.n ? r.sum_true / r.n : 0,
            r.max_true);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    std::vector<std::string> args(argv + 1, argv + argc);
    std::string sampling = "tensortextures-777";
    bool true_k = false;
    for (size_t i = 0; i < args.size();) {
        if (args[i] == "--sampling" && i + 1 < args.size()) {
            sampling = args[i + 1];
            args.erase(args.begin() + std::ptrdiff_t(i), args.begin() + std::ptrdiff_t(i) + 2);
        } else if (args[i] == "--true-k") {
            true_k = true;
            args.erase(args.begin() + std::ptrdiff_t(i));
        } else {
            ++i;
        }
    }
    if (args.size() >= 2 && args[0] == "render") {
        std::vector<double> thetas;
        for (size_t i = 2; i < args.size(); ++i) thetas.push_back(std::atof(args[i].c_str()));
        if (thetas.empty()) thetas = {0, 75};
        return render(args[1], sampling, thetas);
    }
    if (args.size() == 2 && args[0] == "measure") return measure(args[1], true_k);
    fmt::print(stderr,
               "usage: bench_camera_pose render DIR [--sampling NAME] [THETA...]\n"
               "       bench_camera_pose measure DIR [--true-k]\n"
               "measure prints each sample's view error against the true pose: the aligned "
               "pose's, and the corners' alone (--true-k: the aligned pose's with the true "
               "intrinsics instead)\n");
    return 2;
}
