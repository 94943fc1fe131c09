// bench_render: simulator throughput on this machine.
//  1. Rays per second of the default capture (coins, 256², 4 spp, shadows) against a bare
//     loop tracing the same primary and shadow rays through the same Embree scene without
//     sampling or shading, and against raw rtcIntersect1/rtcOccluded1 calls without the
//     tile wrapping; packets of 8 against single primary rays.
//  2. The full default 777-pair capture set (tensortextures-777), rendered in memory
//     and rendered + written as half-float EXR.
// Prints medians over repetitions and the ratios, measured in the same run.
#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <pmmintrin.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <unistd.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include "core/sampling.h"
#include "simulator/capture_set.h"
#include "simulator/renderer.h"

#include "bench/bench_timing.h"

using namespace btf;
using btf::bench::Clock;
using btf::bench::cpu_seconds;
using btf::bench::median;
using btf::bench::seconds_since;
using Eigen::Vector3f;

namespace {

/// Wall and CPU time of one run of f, and the rays it reports.
struct Timing {
    double wall, cpu;
};
template <class F>
Timing timed(F&& f) {
    auto t = Clock::now();
    double c = cpu_seconds();
    f();
    return {seconds_since(t), cpu_seconds() - c};
}

Vector3f vec(const Direction& d) {
    return Vector3f(float(d.x()), float(d.y()), float(d.z()));
}

struct Pair {
    Direction view, light;
};

/// The same primary rays as the renderer (texel grid x spp, without jitter) and a shadow
/// ray per front-lit hit, through HeightfieldScene's tile-wrapping queries; no sampling,
/// no materials, no image.
uint64_t bare_loop(const HeightfieldScene& scene, int size, int spp, const Pair& pair,
                   bool packets) {
    std::atomic<uint64_t> rays{0};
    const Vector3f v = vec(pair.view), l = vec(pair.light), down = -v;
    const int m = int(std::lround(std::sqrt(double(spp))));
    const float scale = float(scene.width()) / float(size);
    tbb::parallel_for(0, size, [&](int y) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        uint64_t local = 0;
        std::vector<Vector3f> origins;
        for (int x = 0; x < size; ++x)
            for (int k = 0; k < spp; ++k) {
                Vector3f base((float(x) + (float(k % m) + 0.5f) / float(m)) * scale,
                              (float(size - y) - (float(k / m) + 0.5f) / float(m)) * scale, 0.0f);
                origins.push_back(scene.primary_origin(base, v));
            }
        std::vector<std::optional<SurfaceHit>> hits(origins.size());
        RayPacket8 packet;
        if (packets) {
            for (size_t k = 0; k < origins.size(); k += 8) {
                packet.count = int(std::min<size_t>(8, origins.size() - k));
                for (int q = 0; q < packet.count; ++q) {
                    packet.origins[q] = origins[k + size_t(q)];
                    packet.directions[q] = down;
                }
                scene.intersect(packet, &hits[k]);
            }
        } else {
            for (size_t k = 0; k < origins.size(); ++k) hits[k] = scene.intersect(origins[k], down);
        }
        local += origins.size();
        std::vector<Vector3f> shadow_origins;
        for (const auto& h : hits)
            if (h && h->normal.dot(l) > 0) shadow_origins.push_back(scene.lift(h->position));
        local += shadow_origins.size();
        if (packets) {
            bool blocked[8];
            for (size_t k = 0; k < shadow_origins.size(); k += 8) {
                packet.count = int(std::min<size_t>(8, shadow_origins.size() - k));
                for (int q = 0; q < packet.count; ++q) {
                    packet.origins[q] = shadow_origins[k + size_t(q)];
                    packet.directions[q] = l;
                }
                scene.occluded(packet, blocked);
            }
        } else {
            for (const Vector3f& o : shadow_origins) {
                volatile bool blocked = scene.occluded(o, l);
                (void)blocked;
            }
        }
        rays += local;
    });
    return rays;
}

/// Raw Embree: one rtcIntersect1 per primary ray (unbounded, unwrapped) and one
/// rtcOccluded1 per front-lit hit; rays leaving the tile just miss.
uint64_t raw_loop(const HeightfieldScene& scene, int size, int spp, const Pair& pair) {
    std::atomic<uint64_t> rays{0};
    const Vector3f v = vec(pair.view), l = vec(pair.light);
    const int m = int(std::lround(std::sqrt(double(spp))));
    const float scale = float(scene.width()) / float(size);
    RTCScene rtc = scene.rtc_scene();
    tbb::parallel_for(0, size, [&](int y) {
        _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
        _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        uint64_t local = 0;
        for (int x = 0; x < size; ++x)
            for (int k = 0; k < spp; ++k) {
                Vector3f base((float(x) + (float(k % m) + 0.5f) / float(m)) * scale,
                              (float(size - y) - (float(k / m) + 0.5f) / float(m)) * scale, 0.0f);
                Vector3f o = scene.primary_origin(base, v);
                RTCRayHit rh;
                std::memset(&rh, 0, sizeof rh);
                rh.ray.org_x = o.x(), rh.ray.org_y = o.y(), rh.ray.org_z = o.z();
                rh.ray.dir_x = -v.x(), rh.ray.dir_y = -v.y(), rh.ray.dir_z = -v.z();
                rh.ray.tfar = INFINITY;
                rh.ray.mask = 0xFFFFFFFFu;
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(rtc, &context, &rh);
                ++local;
                if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
                Vector3f n = Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z).normalized();
                if (n.z() < 0) n = -n;
                if (n.dot(l) <= 0) continue;
                Vector3f p = scene.lift(o - v * rh.ray.tfar);
                RTCRay ray;
                std::memset(&ray, 0, sizeof ray);
                ray.org_x = p.x(), ray.org_y = p.y(), ray.org_z = p.z();
                ray.dir_x = l.x(), ray.dir_y = l.y(), ray.dir_z = l.z();
                ray.tfar = INFINITY;
                ray.mask = 0xFFFFFFFFu;
                rtcOccluded1(rtc, &context, &ray);
                ++local;
            }
        rays += local;
    });
    return rays;
}

}  // namespace

int main(int argc, char** argv) {
    int reps = 5, full_reps = 1, threads = 2;
    bool full = true;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a == "--reps" && i + 1 < argc)
            reps = std::atoi(argv[++i]);
        else if (a == "--full-reps" && i + 1 < argc)
            full_reps = std::atoi(argv[++i]);
        else if (a == "--threads" && i + 1 < argc)
            threads = std::atoi(argv[++i]);
        else if (a == "--no-full")
            full = false;
        else {
            fmt::print(
                stderr,
                "usage: bench_render [--reps N] [--full-reps N] [--threads N] [--no-full]\n");
            return 2;
        }
    }
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));

    const Sampling sampling = load_sampling("tensortextures-777");
    std::vector<Direction> views, lights;
    for (const SampleDirection& v : sampling.views) views.push_back(v.direction);
    for (const SampleDirection& l : sampling.lights) lights.push_back(l.direction);

    auto t_build = Clock::now();
    Surface surface = make_surface("coins");
    double surface_s = seconds_since(t_build);
    RenderOptions options;  // 256², 4 spp, shadows
    t_build = Clock::now();
    Renderer renderer(surface, options);
    double scene_s = seconds_since(t_build);
    RenderOptions single_options = options;
    single_options.packets = false;
    Renderer single(surface, single_options);
    fmt::print(
        "bench_render: {} threads, surface {} ({} x {}) built in {:.3f} s, Embree scene in {:.3f} "
        "s\n",
        threads, surface.spec, surface.field.width(), surface.field.height(), surface_s, scene_s);

    // A spread of pairs from the default set for the per-capture figures.
    std::vector<Pair> pairs;
    for (size_t k = 0; k < 12; ++k)
        pairs.push_back({views[(k * 7 + 3) % views.size()], lights[(k * 5 + 1) % lights.size()]});

    // Each variant: rays per wall second and per CPU second (all threads), median over reps.
    const char* names[] = {"renderer, packets of 8", "renderer, single rays",
                           "bare loop, packets of 8", "bare loop, single rays",
                           "raw rtcIntersect1/Occluded1"};
    constexpr int kVariants = 5;
    std::vector<double> wall_rate[kVariants], cpu_rate[kVariants];
    for (int r = 0; r < reps; ++r)
        for (int v = 0; v < kVariants; ++v) {
            uint64_t rays = 0;
            Timing t = timed([&] {
                for (size_t k = 0; k < pairs.size(); ++k) {
                    const Pair& p = pairs[k];
                    RenderStats stats;
                    if (v == 0) renderer.render(p.view, p.light, k, &stats);
                    if (v == 1) single.render(p.view, p.light, k, &stats);
                    if (v == 0 || v == 1) rays += stats.rays();
                    if (v == 2 || v == 3)
                        rays += bare_loop(renderer.scene(), options.size, options.spp, p, v == 2);
                    if (v == 4) rays += raw_loop(renderer.scene(), options.size, options.spp, p);
                }
            });
            wall_rate[v].push_back(double(rays) / t.wall);
            cpu_rate[v].push_back(double(rays) / t.cpu);
        }
    double wall[kVariants], cpu[kVariants];
    for (int v = 0; v < kVariants; ++v) {
        wall[v] = median(wall_rate[v]);
        cpu[v] = median(cpu_rate[v]);
    }
    fmt::print("default capture (coins, 256², 4 spp, shadows), {} pairs x {} reps, medians:\n",
               pairs.size(), reps);
    fmt::print("  {:30s} {:>14s} {:>18s}\n", "", "Mrays/s (wall)", "Mrays/CPU-second");
    for (int v = 0; v < kVariants; ++v)
        fmt::print("  {:30s} {:14.2f} {:18.2f}\n", names[v], wall[v] / 1e6, cpu[v] / 1e6);
    fmt::print(
        "  ratio renderer / bare loop, packets      {:.3f} wall, {:.3f} CPU  (target >= 0.8)\n",
        wall[0] / wall[2], cpu[0] / cpu[2]);
    fmt::print("  ratio renderer / bare loop, single rays  {:.3f} wall, {:.3f} CPU\n",
               wall[1] / wall[3], cpu[1] / cpu[3]);
    fmt::print("  ratio renderer (packets) / raw Embree    {:.3f} wall, {:.3f} CPU\n",
               wall[0] / wall[4], cpu[0] / cpu[4]);
    fmt::print("  ratio packets / single rays, renderer    {:.3f} wall, {:.3f} CPU\n",
               wall[0] / wall[1], cpu[0] / cpu[1]);

    if (!full) return 0;
    std::vector<CapturePair> jobs;
    for (size_t v = 0; v < views.size(); ++v)
        for (size_t l = 0; l < lights.size(); ++l)
            jobs.push_back({int(v), int(l), views[v], lights[l]});
    std::vector<double> memory_s, memory_cpu, files_s;
    uint64_t rays = 0;
    for (int r = 0; r < full_reps; ++r) {
        std::atomic<uint64_t> counted{0};
        Timing t = timed([&] {
            tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
                RenderStats local;
                renderer.render(jobs[k].view, jobs[k].light, k, &local);
                counted += local.rays();
            });
        });
        memory_s.push_back(t.wall);
        memory_cpu.push_back(t.cpu);
        rays = counted;

        auto dir = std::filesystem::temp_directory_path() /
                   ("btf_bench_render_" + std::to_string(::getpid()));
        std::filesystem::remove_all(dir);
        CaptureFileOptions half;
        half.format = PixelFormat::Half;
        CaptureSetResult result =
            write_capture_set(renderer, jobs, int(lights.size()), 1, dir, half, true);
        files_s.push_back(result.seconds);
        std::filesystem::remove_all(dir);
    }
    fmt::print("full default set: {} pairs at 256², 4 spp, shadows ({:.0f} Mrays), median of {}:\n",
               jobs.size(), double(rays) / 1e6, full_reps);
    fmt::print(
        "  rendered in memory           {:8.2f} s wall, {:.2f} CPU-s ({:.2f} Mrays/s)  (target < "
        "60 s)\n",
        median(memory_s), median(memory_cpu), double(rays) / median(memory_s) / 1e6);
    fmt::print("  rendered + half EXR files    {:8.2f} s wall\n", median(files_s));
    return 0;
}
