// btf animate end to end: a small TensorTexture fitted to simulator captures, mapped on a
// plane and ray traced. Ground truth (a near-orthographic camera along a sampled view, lit
// from a sampled light, against the simulator's rectified capture and Synthesizer's image),
// head-on, the horizon, the three shading modes, determinism over thread counts, and the
// real `btf animate` program with its bad-input errors.
#include <fmt/format.h>
#include <sys/wait.h>
#include <tbb/task_arena.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/gif.h"
#include "core/sampling.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"
#include "pipeline/animate.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"
#include "tests/btf_command.h"

using namespace btf;
namespace fs = std::filesystem;
using Eigen::Vector3f;

namespace {

const fs::path kRoot = fs::path(BTF_BINARY_DIR) / "test_tmp" / "animate";

Vector3f vec(const Direction& d) {
    return Vector3f(float(d.x()), float(d.y()), float(d.z()));
}

/// Simulated captures of the coins surface (32², 2 spp) on a small ring sampling, the model
/// fitted to them at `ranks`, and the captures themselves (index view · lights + light).
struct Fixture {
    std::vector<Direction> views, lights;
    std::vector<Image> captures;
    TensorTexture model;
};

Fixture make_fixture(TuckerRanks ranks) {
    const Sampling s = make_ring_sampling(
        "anim",
        {{Degrees(0), 1, Degrees(0)},
         {Degrees(20), 6, Degrees(0)},
         {Degrees(40), 6, Degrees(30)},
         {Degrees(60), 8, Degrees(0)}},
        {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(45)}, {Degrees(55), 6, Degrees(0)}});
    Fixture f;
    for (const auto& v : s.views) f.views.push_back(v.direction);
    for (const auto& l : s.lights) f.lights.push_back(l.direction);
    RenderOptions ro;
    ro.size = 32;
    ro.spp = 2;
    const Renderer renderer(make_surface("coins:seed=7"), ro);
    const int V = int(f.views.size()), L = int(f.lights.size());
    DataTensor D(V, L, renderer.image_width(), renderer.image_height(), 3);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l) {
            f.captures.push_back(
                renderer.render(f.views[size_t(v)], f.lights[size_t(l)], uint64_t(v * 1000 + l)));
            D.set_image(v, l, f.captures.back().data());
        }
    TuckerOptions o;
    o.ranks = ranks;
    f.model = fit_tensor_texture(D, f.views, f.lights, o);
    return f;
}

/// Bilinear sample of a rectified image at texture coordinates (u, v) in tiles.
void sample_rectified(const Image& image, float u, float v, float* out) {
    const TexelFootprint fp = texel_footprint(u, v, image.width(), image.height());
    for (int c = 0; c < image.channels(); ++c) {
        out[c] = 0;
        for (int i = 0; i < 4; ++i)
            out[c] += fp.weight[i] *
                      image.data()[size_t(fp.texel[i]) * size_t(image.channels()) + size_t(c)];
    }
}

/// A big plane (16 × 16 tiles) and a camera far along `view` with a narrow field.
struct PlaneShot {
    std::unique_ptr<ShapeScene> scene;
    PinholeCamera camera;
};

PlaneShot narrow_plane_shot(const Direction& view, double fov_deg, int width, int height) {
    Shape s;
    s.kind = ShapeKind::Plane;
    s.size = 16;
    s.tiles_per_unit = 1;
    PlaneShot shot;
    shot.scene = std::make_unique<ShapeScene>(s);
    // About 1.2 tiles across the frame at any field of view: the distance scales with 1/fov.
    const double distance = 0.6 / std::tan(0.5 * fov_deg * M_PI / 180);
    shot.camera.width = width;
    shot.camera.height = height;
    shot.camera.vfov_deg = fov_deg;
    shot.camera.target = Vector3f(0.3f, 0.2f, 0);  // off the tile corner
    shot.camera.eye = shot.camera.target + vec(view) * float(distance);
    shot.camera.up = view.z() > 0.999 ? Vector3f(0, 1, 0) : Vector3f(0, 0, 1);
    return shot;
}

/// PSNR of the hit pixels of `frame` against `reference(u, v, out)`, peak `peak`.
template <typename Reference>
double psnr_against(const Image& frame, const ShapeScene& scene, const PinholeCamera& camera,
                    const SceneLight& light, double peak, Reference reference, int* compared) {
    std::vector<TracedPixel> px(size_t(camera.width) * size_t(camera.height));
    scene.trace_rows(camera, light, 0, camera.height, px.data());
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            const TracedPixel& p = px[size_t(y) * size_t(camera.width) + size_t(x)];
            if (!p.hit) continue;
            float want[3];
            reference(p.u, p.v, want);
            for (int c = 0; c < 3; ++c) {
                const double d = double(frame.at(x, y, c)) - double(want[c]);
                sum += d * d;
                ++n;
            }
        }
    *compared = int(n / 3);
    return psnr_db(peak, std::sqrt(sum / double(std::max<size_t>(n, 1))));
}

double image_peak(const Image& image) {
    double peak = 0;
    for (float v : image.values()) peak = std::max(peak, double(std::abs(v)));
    return peak;
}

/// The model's own PSNR on one sample (its reconstruction against the capture).
double sample_psnr(const Fixture& f, int v, int l) {
    const Image& capture = f.captures[size_t(v) * f.lights.size() + size_t(l)];
    std::vector<float> rec(f.model.pixels());
    f.model.tucker.reconstruct(v, l, rec.data());
    double sum = 0;
    for (size_t i = 0; i < rec.size(); ++i) sum += std::pow(double(rec[i]) - capture.data()[i], 2);
    return psnr_db(image_peak(capture), std::sqrt(sum / double(rec.size())));
}

using test::run_btf;

}  // namespace

TEST_CASE("Ground truth: a narrow camera along a sampled view reproduces the rectified capture") {
    // High rank (16 of 21 views, 9 of 11 lights): the fit error is small but not zero, so
    // the comparison with the capture is bounded by it and the one with the synthesized
    // image shows what the animate path itself adds.
    const Fixture f = make_fixture({16, 9, 0});
    const TexelShader shader(f.model);
    const Synthesizer synth(f.model);
    for (const auto& [v, l] : {std::pair{9, 2}, std::pair{16, 7}, std::pair{3, 0}}) {
        const Direction& view = f.views[size_t(v)];
        const Direction& light = f.lights[size_t(l)];
        const Image& capture = f.captures[size_t(v) * f.lights.size() + size_t(l)];
        const Image synthesized = synth.render(view, light);
        for (double fov : {1.0, 0.25}) {
            const PlaneShot shot = narrow_plane_shot(view, fov, 96, 72);
            const FrameRenderer r(*shot.scene, shader);
            SceneLight sun;
            sun.direction = vec(light);
            const Image frame = r.render(shot.camera, sun);
            int n_capture = 0, n_synth = 0;
            const double vs_capture = psnr_against(
                frame, *shot.scene, shot.camera, sun, image_peak(capture),
                [&](float u, float w, float* out) { sample_rectified(capture, u, w, out); },
                &n_capture);
            const double vs_synth = psnr_against(
                frame, *shot.scene, shot.camera, sun, image_peak(capture),
                [&](float u, float w, float* out) { sample_rectified(synthesized, u, w, out); },
                &n_synth);
            const double fit = sample_psnr(f, v, l);
            fmt::print(
                "ground truth view {} ({}) light {} ({}), fov {:.2f}°: animate vs capture "
                "{:.1f} dB (model's fit on this sample {:.1f} dB), vs synthesized {:.1f} dB, "
                "{} pixels\n",
                v, view.to_string(), l, light.to_string(), fov, vs_capture, fit, vs_synth,
                n_capture);
            CHECK(n_capture == 96 * 72);  // the plane fills the frame
            // Against the capture the model's own error dominates: bilinear resampling of
            // both sides at the same uv keeps it (and averages a little of it away), so the
            // render is no worse than the fit on that sample, less 1 dB for the direction
            // tables and the per-pixel spread of the view.
            CHECK(vs_capture >= fit - 1.0);
            // Against Synthesizer's image of the same model only the animate path differs:
            // the direction tables (a fraction of a percent) and the view's spread over the
            // field (±fov/2 about the sample, against ring spacings of 20°).
            CHECK(vs_synth > 40.0);
        }
    }
}

TEST_CASE("A plane seen head-on reproduces the synthesized rectified image, any light") {
    const Fixture f = make_fixture({12, 8, 0});
    const TexelShader shader(f.model);
    const Synthesizer synth(f.model);
    const PlaneShot shot = narrow_plane_shot(Direction(), 0.5, 80, 60);
    const FrameRenderer r(*shot.scene, shader);
    // A sampled light and one between samples.
    for (const Direction& light :
         {f.lights[3], Direction::from_spherical(Degrees(42), Degrees(111))}) {
        SceneLight sun;
        sun.direction = vec(light);
        const Image frame = r.render(shot.camera, sun);
        const Image synthesized = synth.render(Direction(), light);
        int n = 0;
        const double psnr = psnr_against(
            frame, *shot.scene, shot.camera, sun, image_peak(synthesized),
            [&](float u, float w, float* out) { sample_rectified(synthesized, u, w, out); }, &n);
        INFO("light " << light.to_string() << ": " << psnr << " dB");
        CHECK(n == 80 * 60);
        CHECK(psnr > 40.0);
        // Not trivially: the frame has texture (its pixels differ).
        double lo = 1e9, hi = -1e9;
        for (float v : frame.values()) lo = std::min(lo, double(v)), hi = std::max(hi, double(v));
        CHECK(hi - lo > 0.1 * hi);
    }
}

TEST_CASE("Below the horizon: a plane lit from beneath or seen from beneath is black") {
    const Fixture f = make_fixture({6, 4, 0});
    const TexelShader shader(f.model);
    const PlaneShot above =
        narrow_plane_shot(Direction::from_spherical(Degrees(30), Degrees(20)), 10, 32, 24);
    const FrameRenderer r(*above.scene, shader);
    SceneLight sun;
    sun.direction = Vector3f(0.2f, 0.3f, 0.9f).normalized();
    FrameTimings t;
    const Image lit = r.render(above.camera, sun, {}, ShadeMode::Fast, &t);
    CHECK(t.hits == 32 * 24);
    CHECK(image_peak(lit) > 0.05);
    sun.direction = Vector3f(0.2f, 0.3f, -0.1f).normalized();
    CHECK(image_peak(r.render(above.camera, sun)) == 0);
    CHECK(image_peak(r.render(above.camera, sun, {}, ShadeMode::FullPerPixel)) == 0);
    PinholeCamera below = above.camera;
    below.eye.z() = -below.eye.z();
    sun.direction = Vector3f(0.2f, 0.3f, 0.9f).normalized();
    const Image from_below = r.render(below, sun, {}, ShadeMode::Fast, &t);
    CHECK(t.hits == 32 * 24);
    CHECK(image_peak(from_below) == 0);
}

TEST_CASE("Shading modes agree, and frames are identical run to run and on 1 or 2 threads") {
    const Fixture f = make_fixture({12, 8, 0});
    const TexelShader shader(f.model);
    for (ShapeKind kind : {ShapeKind::Box, ShapeKind::Cylinder}) {
        Shape s;
        s.kind = kind;
        s.tiles_per_unit = 2;
        const ShapeScene scene(s);
        const FrameRenderer r(scene, shader, false);  // the naive evaluation has no mipmaps
        const PinholeCamera cam = orbit_camera(scene, Degrees(50), Degrees(-70), 30, 64, 48);
        for (bool point : {false, true}) {
            INFO(shape_kind_name(kind) << (point ? " point light" : " directional light"));
            const SceneLight light = orbit_light(scene, Degrees(40), Degrees(-20), point);
            const Image fast = r.render(cam, light);
            const Image full = r.render(cam, light, {}, ShadeMode::FullPerPixel);
            const Image naive = r.render(cam, light, {}, ShadeMode::Naive);
            double e_full = 0, e_naive = 0;
            for (size_t i = 0; i < fast.size(); ++i) {
                e_full = std::max(e_full, double(std::abs(fast.data()[i] - full.data()[i])));
                e_naive = std::max(e_naive, double(std::abs(fast.data()[i] - naive.data()[i])));
            }
            const double peak = image_peak(naive);
            CHECK(peak > 0.05);
            CHECK(e_full < 1e-4 * peak);   // contraction order only
            CHECK(e_naive < 0.02 * peak);  // the direction tables
            Image one, two;
            tbb::task_arena(1).execute([&] { one = r.render(cam, light); });
            tbb::task_arena(2).execute([&] { two = r.render(cam, light); });
            CHECK(one.values() == fast.values());
            CHECK(two.values() == fast.values());
        }
    }
    // The default path — mipmaps, and the light contracted on a plane that fills the frame
    // (more lit pixels than texels) — is as deterministic.
    Shape plane;
    plane.tiles_per_unit = 3;
    const ShapeScene scene(plane);
    const FrameRenderer r(scene, shader);
    const PinholeCamera cam = orbit_camera(scene, Degrees(35), Degrees(-80), 30, 64, 48);
    const SceneLight sun = orbit_light(scene, Degrees(40), Degrees(10), false);
    FrameTimings t;
    const Image ref = r.render(cam, sun, {}, ShadeMode::Fast, &t);
    CHECK(t.hits > f.model.width * f.model.height);
    CHECK(image_peak(ref) > 0.05);
    Image one, two;
    tbb::task_arena(1).execute([&] { one = r.render(cam, sun); });
    tbb::task_arena(2).execute([&] { two = r.render(cam, sun); });
    CHECK(one.values() == ref.values());
    CHECK(two.values() == ref.values());
}

TEST_CASE("texture_lod: the footprint in texels, across the seam, at the frame's edge") {
    // A 3 × 2 frame on a 32 × 16 texture: u steps 1/16 tile per pixel (2 texels), v steps
    // 1/8 tile per row (2 texels); the last column wraps across a seam (u from 2.9375 to 0).
    std::vector<TracedPixel> px(6);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x) {
            TracedPixel& p = px[size_t(y * 3 + x)];
            p.hit = true;
            p.face = Face::Side;
            p.u = x == 2 ? 0.0f : 2.875f + 0.0625f * float(x);
            p.v = 0.5f - 0.125f * float(y);
        }
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 3; ++x)
            CHECK(texture_lod(px.data(), 3, 2, x, y, 32, 16) == Approx(1.0f).margin(1e-4));
    px[1].face = Face::CapTop;  // no neighbour on its own face: no footprint
    px[4].hit = false;
    CHECK(texture_lod(px.data(), 3, 2, 1, 0, 32, 16) == 0.0f);
}

TEST_CASE("Mipmaps: a minified plane is closer to a supersampled render than without them") {
    const Fixture f = make_fixture({12, 8, 0});
    const TexelShader shader(f.model);
    Shape s;
    s.size = 8;
    s.tiles_per_unit = 2;  // 16 × 16 tiles of 32² texels on the plane
    const ShapeScene scene(s);
    SceneLight sun;
    sun.direction = vec(f.lights[2]);
    const PinholeCamera small = orbit_camera(scene, Degrees(30), Degrees(-60), 30, 48, 36);
    PinholeCamera big = small;  // 4 × 4 samples per pixel of `small`
    big.width *= 4;
    big.height *= 4;
    const Image mip = FrameRenderer(scene, shader, true).render(small, sun);
    const Image plain = FrameRenderer(scene, shader, false).render(small, sun);
    const Image fine = FrameRenderer(scene, shader, false).render(big, sun);
    double e_mip = 0, e_plain = 0;
    for (int y = 0; y < small.height; ++y)
        for (int x = 0; x < small.width; ++x)
            for (int c = 0; c < 3; ++c) {
                double ref = 0;
                for (int k = 0; k < 16; ++k) ref += fine.at(4 * x + k % 4, 4 * y + k / 4, c) / 16;
                e_mip += std::pow(mip.at(x, y, c) - ref, 2);
                e_plain += std::pow(plain.at(x, y, c) - ref, 2);
            }
    INFO("squared error with mipmaps " << e_mip << ", without " << e_plain);
    CHECK(e_mip < 0.7 * e_plain);
}

TEST_CASE("auto_exposure puts the 99th percentile of the lit pixels at 0.9") {
    Image img(100, 2, 3);
    for (int x = 0; x < 100; ++x) img.at(x, 0, 1) = float(x + 1);  // row 1 stays black
    CHECK(auto_exposure(img) == Approx(0.9 / 100));
    CHECK(auto_exposure(Image(4, 4, 3)) == 1);
}

TEST_CASE("btf animate writes numbered frames and an animated GIF, and bad input exits 2") {
    fs::create_directories(kRoot);
    const Fixture f = make_fixture({8, 6, 0});
    const fs::path model = kRoot / "model.ttex";
    write_ttex(model, f.model);
    const fs::path out = kRoot / "cyl";
    fs::remove_all(out);
    auto r =
        run_btf(fmt::format("animate --model {} --shape cylinder --frames 3 --orbit both "
                            "--size 64x48 --exr -o {}",
                            model.string(), out.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("animating") != std::string::npos);  // the progress bar
    for (int i = 0; i < 3; ++i) {
        const Image png = read_image(out / fmt::format("frame_{:04d}.png", i));
        CHECK(png.width() == 64);
        CHECK(png.height() == 48);
        CHECK(image_peak(png) > 0.2);  // exposed: not black
        CHECK(fs::exists(out / fmt::format("frame_{:04d}.exr", i)));
    }
    CHECK(!fs::exists(out / "frame_0003.png"));
    CHECK(count_frames(out / "animation.gif") == 3);
    // The frames move: the orbit changes the picture.
    CHECK(read_image(out / "frame_0000.png").values() !=
          read_image(out / "frame_0001.png").values());
    r = run_btf(fmt::format("-q animate --model {} --shape box --frames 2 --size 32x24 -o {}",
                            model.string(), (kRoot / "box").string()));
    CHECK(r.status == 0);
    CHECK(r.output.find("animating") == std::string::npos);  // --quiet
    CHECK(count_frames(kRoot / "box" / "animation.gif") == 2);

    struct Bad {
        std::string args, message;
    };
    const std::string m = model.string();
    for (const Bad& b :
         {Bad{"--model " + (kRoot / "none.ttex").string(), "none.ttex"},
          Bad{"--model " + m + " --shape sphere", "shape: 'sphere' is not plane, cylinder or box"},
          Bad{"--model " + m + " --frames 0", "frames: 0 is not a positive frame count"},
          Bad{"--model " + m + " --size 64by48",
              "--size: \"64by48\" is not WIDTHxHEIGHT in pixels"},
          Bad{"--model " + m + " --orbit moon", "orbit: 'moon' is not camera, light or both"}}) {
        const fs::path bad = kRoot / "bad";
        fs::remove_all(bad);
        r = run_btf(fmt::format("-q animate {} -o {}", b.args, bad.string()));
        INFO(b.args << " → " << r.output);
        CHECK(r.status == 2);
        CHECK(r.output.find(b.message) != std::string::npos);
        CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
        CHECK(!fs::exists(bad));
    }
}
