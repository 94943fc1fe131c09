// The real camera path's cost per sample against the simulated capture it processes: the
// perspective render (Embree, 640 x 480, 4 rays/pixel in the window, 16 on the printed
// frame) and sensor exposures are the "camera"; merging the exposure series, vignetting
// correction, marker detection and pose, white-reference normalisation and the
// area-filtered warp to the texture plane are what a real capture adds, run as a capture
// runs them (one CaptureProcessor: the calibrated lens' rays computed once). Medians over
// several samples, and their ratio; and the plate pose alone with and without the print's
// alignment (plate_alignment.h).
#include <fmt/format.h>

#include <chrono>
#include <vector>

#include "acquisition/perspective_capture.h"
#include "bench/bench_timing.h"
#include "rig/rig_model.h"

using namespace btf;

int main() {
    RigModel rig = load_rig("arm4");
    CameraModel camera = load_camera_model("default");
    Surface surface = make_surface("coins:size=256");
    SamplePlate plate = make_sample_plate();
    PerspectiveRenderer renderer(&surface, plate, camera.intrinsics, {4, true});
    // Made once per capture, as the acquisition does (the lens' rays computed here).
    const CaptureProcessor processor(camera, plate, rig, 256, 256);
    const SensorRays lens(camera.intrinsics);
    using clock = std::chrono::steady_clock;
    auto secs = [](clock::duration d) { return std::chrono::duration<double>(d).count(); };
    std::vector<double> render_s, expose_s, process_s, corners_s, aligned_s;
    int frames = 0;
    for (int i = 0; i < 7; ++i) {
        AxisPositions axes;
        axes[Axis::CameraTilt] = 10.0 * (i % 6);
        axes[Axis::Turntable] = 40.0 * i;
        axes[Axis::LightTilt] = 35;
        axes[Axis::LightAzimuth] = 100.0 + 30 * i;
        CameraPlacement pl = place_camera(rig, camera, axes, uint64_t(i));
        auto t0 = clock::now();
        Image radiance = renderer.render(pl.camera, pl.lamp, uint64_t(i));
        auto t1 = clock::now();
        std::vector<ExposureFrame> series;
        for (double t : {0.5, 2.0, 8.0}) {
            Image black(radiance.width(), radiance.height(), 3);
            series.push_back({expose(radiance, camera, t, uint64_t(i) * 10 + 1),
                              expose(black, camera, t, uint64_t(i) * 10 + 2), t});
        }
        auto t2 = clock::now();
        ProcessedCapture p = processor.process(series, axes);
        auto t3 = clock::now();
        if (!p.problem.empty()) fmt::print("sample {}: {}\n", i, p.problem);
        // The pose alone, with and without the print's alignment, on the same merged frame.
        PoseOptions corners_only;
        corners_only.align = false;
        auto t4 = clock::now();
        estimate_plate_pose(p.hdr.radiance, plate, lens, corners_only);
        auto t5 = clock::now();
        estimate_plate_pose(p.hdr.radiance, plate, lens);
        auto t6 = clock::now();
        corners_s.push_back(secs(t5 - t4));
        aligned_s.push_back(secs(t6 - t5));
        frames = int(series.size());
        render_s.push_back(secs(t1 - t0));
        expose_s.push_back(secs(t2 - t1));
        process_s.push_back(secs(t3 - t2));
    }
    double r = bench::median(render_s), e = bench::median(expose_s), p = bench::median(process_s);
    fmt::print(
        "perspective render 640x480 4 spp, printed frame 16 (coins 256, shadows): median {:.1f} "
        "ms\n",
        1e3 * r);
    fmt::print("sensor exposures ({} frames + dark frames): median {:.1f} ms\n", frames, 1e3 * e);
    fmt::print("HDR merge + pose + normalise + rectify to 256x256: median {:.1f} ms\n", 1e3 * p);
    fmt::print("processing / render: {:.2f}x\n", p / r);
    const double c = bench::median(corners_s), a = bench::median(aligned_s);
    fmt::print(
        "plate pose: ChArUco corners alone median {:.1f} ms, with the print's alignment {:.1f} "
        "ms ({:.2f}x)\n",
        1e3 * c, 1e3 * a, a / c);
}
