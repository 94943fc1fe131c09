// animate_bench: `btf animate` frames per second at 640×480 on 2 threads for the plane, the
// cylinder and the box (the command's default camera and light), with a TensorTexture of
// ranks (12, 8) fitted to simulated coins captures at 256² RGB on the default 37 × 21
// sampling. Per shape: the fast path (direction tables, texel-major mipmapped basis, the
// light contracted once per flat face with enough lit pixels under a directional light), the
// full per-pixel Rv·Rl contraction with and without mipmaps, and the naive baseline measured
// on the same frame (barycentric weights found in the triangulations per pixel, the basis
// read image-major at full resolution), with the ratios (wall and CPU time: the machine is
// shared); the split between tracing, contraction and shading; packets against single rays.
// Medians of repeated frames.
#include <fmt/format.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <string>
#include <vector>

#include "bench/bench_timing.h"
#include "core/sampling.h"
#include "fitting/texel_shader.h"
#include "pipeline/animate.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"

using namespace btf;
using namespace btf::bench;

namespace {

TensorTexture fit_coins(int size) {
    const Sampling s = load_sampling("tensortextures-777");
    std::vector<Direction> views, lights;
    for (const auto& v : s.views) views.push_back(v.direction);
    for (const auto& l : s.lights) lights.push_back(l.direction);
    RenderOptions ro;
    ro.size = size;
    ro.spp = 1;
    const Renderer renderer(make_surface("coins:seed=7"), ro);
    DataTensor D(int(views.size()), int(lights.size()), renderer.image_width(),
                 renderer.image_height(), 3);
    auto t0 = Clock::now();
    for (int v = 0; v < D.views(); ++v)
        for (int l = 0; l < D.lights(); ++l)
            D.set_image(v, l,
                        renderer.render(views[size_t(v)], lights[size_t(l)], uint64_t(v * 1000 + l))
                            .data());
    std::printf("rendered %d x %d coins captures at %dx%d in %.1f s\n", D.views(), D.lights(),
                D.width(), D.height(), seconds_since(t0));
    t0 = Clock::now();
    TuckerOptions o;
    o.ranks = TuckerRanks{12, 8, 0};
    TensorTexture m = fit_tensor_texture(D, views, lights, o);
    std::printf("fitted ranks (12, 8) in %.2f s, PSNR %.1f dB\n", seconds_since(t0),
                m.stats.psnr_db);
    return m;
}

struct Measured {
    double wall = 0, cpu = 0, trace = 0, contract = 0, shade = 0;
    int hits = 0;
};

Measured measure(const FrameRenderer& r, const PinholeCamera& cam, const SceneLight& light,
                 ShadeMode mode, int reps, const TraceOptions& trace_options = {}) {
    std::vector<double> wall, cpu, trace, contract, shade;
    Measured m;
    for (int i = 0; i < reps + 1; ++i) {
        FrameTimings t;
        const auto t0 = Clock::now();
        const double c0 = cpu_seconds();
        r.render(cam, light, trace_options, mode, &t);
        if (i == 0) continue;  // warm-up
        wall.push_back(seconds_since(t0));
        cpu.push_back(cpu_seconds() - c0);
        trace.push_back(t.trace);
        contract.push_back(t.contract);
        shade.push_back(t.shade);
        m.hits = t.hits;
    }
    m.wall = median(wall);
    m.cpu = median(cpu);
    m.trace = median(trace);
    m.contract = median(contract);
    m.shade = median(shade);
    return m;
}

}  // namespace

int main(int argc, char** argv) {
    const int size = argc > 1 ? std::stoi(argv[1]) : 256;
    const int reps = argc > 2 ? std::stoi(argv[2]) : 15;
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
    std::printf(
        "animate_bench: 640x480, 2 threads, model %dx%d RGB ranks (12, 8), %d frames "
        "per median\n",
        size, size, reps);
    const TensorTexture model = fit_coins(size);
    auto t0 = Clock::now();
    const TexelShader shader(model);
    std::printf("shader set-up (direction tables %d², texel-major basis): %.1f ms\n",
                TexelShaderOptions{}.table_size, seconds_since(t0) * 1e3);

    {
        // The light contraction alone: one streaming pass over the texel-major basis.
        std::vector<double> wall;
        const Eigen::Vector3f l = Eigen::Vector3f(0.61f, -0.35f, 0.707f).normalized();
        for (int i = 0; i < 11; ++i) {
            const auto t = Clock::now();
            const auto lc = shader.contract_light(l);
            if (i > 0) wall.push_back(seconds_since(t));
        }
        const double bytes = double(model.pixels()) * model.tucker.view_rank() *
                             model.tucker.light_rank() * sizeof(float);
        std::printf("light contraction: median %.1f ms (%.1f GB/s over the %.0f MB basis)\n",
                    median(wall) * 1e3, bytes / median(wall) * 1e-9, bytes * 1e-6);
    }

    struct Case {
        ShapeKind kind;
        bool point;
    };
    for (const Case& c : {Case{ShapeKind::Plane, false}, Case{ShapeKind::Cylinder, false},
                          Case{ShapeKind::Box, false}, Case{ShapeKind::Box, true}}) {
        Shape s;
        s.kind = c.kind;
        s.tiles_per_unit = 2;  // as `btf animate` sets them up
        if (c.kind == ShapeKind::Box) s.size = 1.5;
        const ShapeScene scene(s);
        const FrameRenderer r(scene, shader);
        const AnimateOptions defaults;
        const PinholeCamera cam =
            orbit_camera(scene, Degrees(defaults.camera_theta_deg),
                         Degrees(defaults.camera_phi_deg), defaults.fov_deg, 640, 480);
        const SceneLight light = orbit_light(scene, Degrees(defaults.light_theta_deg),
                                             Degrees(defaults.light_phi_deg), c.point);
        const Measured fast = measure(r, cam, light, ShadeMode::Fast, reps);
        const Measured full = measure(r, cam, light, ShadeMode::FullPerPixel, reps);
        // The same without mipmaps: every lookup at full resolution, as the naive baseline
        // reads, so its ratio shows what the tables and the texel-major layout alone buy.
        const FrameRenderer level0(scene, shader, false);
        const Measured flat = measure(level0, cam, light, ShadeMode::FullPerPixel, reps);
        const Measured naive = measure(r, cam, light, ShadeMode::Naive, std::max(3, reps / 5));
        std::printf("\n%s, %s light: %d of %d pixels hit\n", shape_kind_name(c.kind),
                    c.point ? "point" : "directional", fast.hits, 640 * 480);
        auto line = [&](const char* name, const Measured& m) {
            std::printf(
                "  %-28s %7.1f ms/frame = %6.1f fps (trace %5.1f, contract %5.1f, shade "
                "%6.1f ms; CPU %6.1f ms)  %6.1fx naive (CPU %6.1fx)\n",
                name, m.wall * 1e3, 1 / m.wall, m.trace * 1e3, m.contract * 1e3, m.shade * 1e3,
                m.cpu * 1e3, naive.wall / m.wall, naive.cpu / m.cpu);
        };
        line("fast", fast);
        line("full Rv*Rl per pixel", full);
        line("full, no mipmaps", flat);
        line("naive (baseline)", naive);
        const Measured singles = measure(r, cam, light, ShadeMode::Fast, reps, {false, false});
        std::printf(
            "  tracing: packets of 8 (rtcIntersect8) %.1f ms, single rays %.1f ms = %.2fx\n",
            fast.trace * 1e3, singles.trace * 1e3, singles.trace / fast.trace);
        std::printf(
            "  shading ns/hit pixel: fast %.0f, full %.0f, naive %.0f; tracing %.0f ns/ray\n",
            fast.shade * 1e9 / fast.hits, full.shade * 1e9 / full.hits,
            naive.shade * 1e9 / naive.hits, fast.trace * 1e9 / (640 * 480));
    }
    return 0;
}
