// bench_capture: what the capture runner costs on top of the work it orchestrates.
//  1. Per-sample runner overhead with an instant rig and a camera that hands back a ready
//     image: everything left is the runner's own work (EXR write, checksum, fsynced journal
//     line, periodic manifest). Baseline in the same run: writing the same images bare.
//  2. Per-sample overhead on the arm4 rig through the simulated grblHAL board on a pty:
//     wall time minus the modelled motion, settle and exposure (all at the time scale).
//  3. Render-only throughput for the default 777 set (coins, 256², 4 spp, shadows) through
//     the runner, against the same renders in a bare parallel loop without writing.
// Prints medians over repetitions and the ratios. Options: --reps N, --size N, --skip-777.
#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

#include "acquisition/capture_runner.h"
#include "acquisition/grbl_capture_rig.h"
#include "acquisition/simulated_camera.h"
#include "core/sampling.h"
#include "rig/grbl_simulator.h"
#include "simulator/random.h"

#include "bench/bench_timing.h"

using namespace btf;
namespace fs = std::filesystem;
using btf::bench::Clock;
using btf::bench::cpu_seconds;
using btf::bench::median;
using btf::bench::seconds_since;

namespace {

fs::path fresh(const std::string& name) {
    fs::path p =
        fs::temp_directory_path() / fmt::format("btf_bench_capture_{}_{}", ::getpid(), name);
    fs::remove_all(p);
    return p;
}

/// Hands back one prepared image: a camera that costs nothing.
class ReadyCamera : public Camera {
  public:
    explicit ReadyCamera(Image image) : image_(std::move(image)) {}
    std::string description() const override { return "ready image"; }
    Image capture(const CaptureRequest&) override { return image_; }
    bool concurrent() const override { return true; }

  private:
    Image image_;
};

/// Arrives at once: a rig that costs nothing.
class InstantRig : public CaptureRig {
  public:
    std::string description() const override { return "instant"; }
    void home() override {}
    AxisPositions move_to(const AxisPositions& t) override { return t; }
    void trigger() override {}
    void reconnect() override {}
};

/// Times another rig's homing, so it can be taken out of the per-sample figures.
class TimedRig : public CaptureRig {
  public:
    explicit TimedRig(CaptureRig& rig) : rig_(rig) {}
    std::string description() const override { return rig_.description(); }
    void home() override {
        auto t = Clock::now();
        rig_.home();
        home_s += seconds_since(t);
    }
    AxisPositions move_to(const AxisPositions& t) override { return rig_.move_to(t); }
    void trigger() override { rig_.trigger(); }
    void reconnect() override { rig_.reconnect(); }
    double home_s = 0;

  private:
    CaptureRig& rig_;
};

Image test_image(int size) {
    Image img(size, size, 3);
    uint64_t s = 1;
    for (float& v : img.values()) {
        s = mix64(s);
        v = float(s >> 40) / float(1 << 24);
    }
    return img;
}

/// Steps for every reachable pair of a sampling, view-major, first IK branch; the model's
/// move time between consecutive steps.
std::vector<CaptureStep> steps_for(const RigModel& rig, Dataset& d, double* model_s) {
    std::vector<CaptureStep> out;
    AxisPositions at = home_positions(rig);
    *model_s = 0;
    for (auto& e : d.entries) {
        auto b = inverse_kinematics(rig, {e.view_requested, e.light_requested});
        if (b.empty() ||
            e.view_requested.angle_to(e.light_requested).degrees().value < rig.min_separation_deg) {
            e.status = SampleStatus::Excluded;
            continue;
        }
        CaptureStep s;
        s.view = e.view;
        s.light = e.light;
        s.axes = b.front();
        s.move_s = move_time(rig, at, s.axes);
        *model_s += s.move_s;
        at = s.axes;
        out.push_back(s);
    }
    return out;
}

CaptureOptions quiet() {
    CaptureOptions o;
    o.quiet = true;
    o.keep_free_bytes = 0;
    o.log = [](const std::string& line) { fmt::print(stderr, "{}\n", line); };
    return o;
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 3, size = 256;
    bool skip_777 = false;
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--reps") && i + 1 < argc)
            reps = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--size") && i + 1 < argc)
            size = std::atoi(argv[++i]);
        else if (!std::strcmp(argv[i], "--skip-777"))
            skip_777 = true;
    }
    RigModel rig = load_rig("arm4");

    // 1. Runner overhead with nothing to wait for.
    {
        Sampling s = load_sampling("tensortextures-777");
        s.views.resize(10);  // 10 x 21 = 210 samples
        Image img = test_image(size);
        std::vector<double> runner, bare;
        size_t n = 0;
        for (int r = 0; r < reps; ++r) {
            fs::path dir = fresh("overhead");
            Dataset d = open_capture_dataset(
                make_dataset(dir, s, "instant", "ready image", 1, size, size, 3), false, {});
            std::vector<CaptureStep> steps;  // every pair: the instant rig reaches anything
            for (const auto& e : d.entries) {
                CaptureStep st;
                st.view = e.view;
                st.light = e.light;
                steps.push_back(st);
            }
            n = steps.size();
            ReadyCamera cam(img);
            InstantRig instant;
            RigConnection conn{&instant, [](const AxisPositions&) { return ViewLight{}; }};
            auto t = Clock::now();
            run_capture(d, steps, cam, &conn, quiet());
            runner.push_back(seconds_since(t) / double(n));

            fs::path bare_dir = fresh("bare");
            fs::create_directories(bare_dir);
            t = Clock::now();
            for (size_t i = 0; i < n; ++i)
                write_image(bare_dir / fmt::format("{}.exr", i), img, {},
                            {PixelFormat::Half, "zip"});
            bare.push_back(seconds_since(t) / double(n));
            fs::remove_all(dir);
            fs::remove_all(bare_dir);
        }
        double mr = median(runner), mb = median(bare);
        fmt::print("runner, instant rig and camera, {}x{} half EXR, {} samples x {} reps:\n", size,
                   size, n, reps);
        fmt::print("  per sample through the runner   {:8.3f} ms (median)\n", mr * 1e3);
        fmt::print("  per sample bare write_image     {:8.3f} ms (median, baseline)\n", mb * 1e3);
        fmt::print("  runner overhead beyond the write {:7.3f} ms; ratio runner/bare {:.2f}\n",
                   (mr - mb) * 1e3, mr / mb);
    }

    // 2. On the simulated board over a pty.
    {
        const double scale = 20;
        Sampling s =
            make_ring_sampling("bench", {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(0)}},
                               {{Degrees(50), 4, Degrees(0)}});
        std::vector<double> overhead;
        size_t n = 0;
        double model_s = 0;
        for (int r = 0; r < reps; ++r) {
            GrblSimulatorOptions so = simulator_for_rig(rig, "main");
            so.time_scale = scale;
            GrblSimulator sim(so);
            RigDriverOptions ro;
            ro.addresses["main"] = sim.address();
            ro.timing.banner_wait = std::chrono::milliseconds(300);
            ro.timing.poll = std::chrono::milliseconds(20);
            GrblCaptureRig grbl(rig, ro);
            TimedRig timed(grbl);
            fs::path dir = fresh("grbl");
            Dataset d = open_capture_dataset(
                make_dataset(dir, s, rig.name, "ready image", 1, 64, 64, 3), false, {});
            std::vector<CaptureStep> steps = steps_for(rig, d, &model_s);
            n = steps.size();
            ReadyCamera cam(test_image(64));
            RigConnection conn{&timed,
                               [&](const AxisPositions& p) { return forward_kinematics(rig, p); }};
            CaptureOptions o = quiet();
            o.settle_wait_s = rig.settle_s / scale;
            o.exposure_wait_s = rig.exposure_s / scale;
            auto t = Clock::now();
            run_capture(d, steps, cam, &conn, o);
            double wall = seconds_since(t) - timed.home_s;
            double waits = (model_s + double(n) * (rig.settle_s + rig.exposure_s)) / scale;
            overhead.push_back((wall - waits) / double(n));
            fs::remove_all(dir);
        }
        fmt::print(
            "runner on arm4 through the simulated grblHAL board (pty, time scale {}), {} "
            "samples x {} reps:\n",
            scale, n, reps);
        fmt::print(
            "  modelled motion + settle + exposure per sample {:8.2f} ms\n",
            (model_s + double(n) * (rig.settle_s + rig.exposure_s)) / scale / double(n) * 1e3);
        fmt::print(
            "  runner overhead per sample beyond them          {:8.2f} ms (median; protocol "
            "round trips, status polling, trigger pulse, write, journal)\n",
            median(overhead) * 1e3);
    }

    // 3. Render-only throughput for the default 777 set.
    if (!skip_777) {
        Sampling s = load_sampling("tensortextures-777");
        RenderOptions ro;
        ro.size = size;
        ro.spp = 4;
        SimulatedCamera cam("coins", ro);
        std::vector<double> runner, bare, runner_cpu, bare_cpu;
        size_t n = s.pair_count();
        int r777 = std::max(1, std::min(reps, 2));
        for (int r = 0; r < r777; ++r) {
            auto t = Clock::now();
            double c = cpu_seconds();
            tbb::parallel_for(size_t(0), n, [&](size_t i) {
                CaptureRequest q;
                q.view_dir = s.views[i / s.lights.size()].direction;
                q.light_dir = s.lights[i % s.lights.size()].direction;
                q.seed = 1;
                q.sample_index = i;
                Image img = cam.capture(q);
                if (img.empty()) std::abort();
            });
            bare.push_back(seconds_since(t));
            bare_cpu.push_back(cpu_seconds() - c);
            fs::path dir = fresh("777");
            Dataset d = open_capture_dataset(
                make_dataset(dir, s, "none", cam.description(), 1, cam.width(), cam.height(), 3),
                false, {});
            t = Clock::now();
            c = cpu_seconds();
            run_capture(d, {}, cam, nullptr, quiet());
            runner.push_back(seconds_since(t));
            runner_cpu.push_back(cpu_seconds() - c);
            fs::remove_all(dir);
        }
        double mr = median(runner), mb = median(bare);
        fmt::print(
            "render-only, tensortextures-777 ({} pairs), coins {}x{} 4 spp shadows, {} reps:\n", n,
            cam.width(), cam.height(), r777);
        fmt::print("  bare parallel renders (no files)  {:7.2f} s  {:6.1f} samples/s (baseline)\n",
                   mb, double(n) / mb);
        fmt::print("  btf capture --no-rig (runner)     {:7.2f} s  {:6.1f} samples/s\n", mr,
                   double(n) / mr);
        fmt::print("  ratio runner/bare {:.3f} wall, {:.3f} CPU ({:.1f} s vs {:.1f} s CPU)\n",
                   mr / mb, median(runner_cpu) / median(bare_cpu), median(runner_cpu),
                   median(bare_cpu));
    }
    return 0;
}
