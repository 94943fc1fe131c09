#include "pipeline/animate.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <numbers>
#include <tuple>

#include "core/clock.h"
#include "core/error.h"
#include "core/gif.h"
#include "core/image_ops.h"
#include "core/progress.h"
#include "core/srgb.h"
#include "fitting/synthesis.h"
#include "fitting/ttex.h"

namespace btf {

using Eigen::Vector3f;

namespace {

constexpr int kRowsPerTask = 4;
constexpr int kShadeTile = 16;

Vector3f world_direction(Degrees theta, Degrees phi) {
    const Direction d = Direction::from_spherical(theta, phi);
    return Vector3f(float(d.x()), float(d.y()), float(d.z()));
}

}  // namespace

FrameRenderer::FrameRenderer(const ShapeScene& scene, const TexelShader& shader, bool mipmaps)
    : scene_(scene), shader_(shader), mipmaps_(mipmaps) {}

float texture_lod(const TracedPixel* pixels, int width, int height, int x, int y, int tex_width,
                  int tex_height) {
    const TracedPixel& p = pixels[size_t(y) * size_t(width) + size_t(x)];
    float longest = 0;
    auto step = [&](int nx, int ny) {
        if (nx < 0 || ny < 0 || nx >= width || ny >= height) return false;
        const TracedPixel& q = pixels[size_t(ny) * size_t(width) + size_t(nx)];
        if (!q.hit || q.face != p.face) return false;
        float du = q.u - p.u, dv = q.v - p.v;
        du -= std::round(du);  // the texture repeats: a whole tile is no step (the seam)
        dv -= std::round(dv);
        longest = std::max(longest, std::hypot(du * float(tex_width), dv * float(tex_height)));
        return true;
    };
    if (!step(x + 1, y)) step(x - 1, y);
    if (!step(x, y + 1)) step(x, y - 1);
    return longest > 0 ? std::log2(longest) : 0.0f;
}

Image FrameRenderer::render(const PinholeCamera& camera, const SceneLight& light,
                            const TraceOptions& trace, ShadeMode mode,
                            FrameTimings* timings) const {
    validate(camera);
    const int W = camera.width, H = camera.height, C = shader_.channels();
    std::lock_guard lock(mutex_);
    std::vector<TracedPixel>& pixels = pixels_;
    pixels.resize(size_t(W) * size_t(H));
    FrameTimings t;
    auto start = std::chrono::steady_clock::now();
    tbb::parallel_for(tbb::blocked_range<int>(0, H, kRowsPerTask), [&](const auto& rows) {
        scene_.trace_rows(camera, light, rows.begin(), rows.end(),
                          &pixels[size_t(rows.begin()) * size_t(W)], trace);
    });
    t.trace = seconds_since(start);

    // Under a directional light every pixel of a flat face shares its local light
    // direction: contract the light mode once for each such face in view — where it pays.
    // The contraction streams the whole basis (every level) once; it saves the Rl-fold
    // work per pixel. bench_animate measures the break-even near 0.7 lit pixels per
    // texel (256², ranks (12, 8), 2 cores): contract a face with at least one per texel.
    start = std::chrono::steady_clock::now();
    std::array<const TracedPixel*, kFaceCount> first{};
    std::array<size_t, kFaceCount> lit{};
    for (const TracedPixel& p : pixels)
        if (p.hit) {
            ++t.hits;
            if (p.irradiance <= 0 || p.light.z() <= 0 || p.view.z() <= 0) continue;
            if (!first[size_t(p.face)]) first[size_t(p.face)] = &p;
            ++lit[size_t(p.face)];
        }
    const int tex_w = shader_.model().width, tex_h = shader_.model().height;
    const size_t texels = size_t(tex_w) * size_t(tex_h);
    std::array<const TexelShader::LightContraction*, kFaceCount> contracted{};
    if (mode == ShadeMode::Fast && light.directional)
        for (int f = 0; f < kFaceCount; ++f)
            if (first[size_t(f)] && Face(f) != Face::Side && lit[size_t(f)] >= texels) {
                shader_.contract_light(first[size_t(f)]->light, contractions_[size_t(f)]);
                contracted[size_t(f)] = &contractions_[size_t(f)];
            }
    t.contract = seconds_since(start);

    start = std::chrono::steady_clock::now();
    Image image(W, H, C);
    // Shaded in small square tiles: neighbouring pixels share texels, and a tile's texels
    // stay in cache where a full row's would not.
    tbb::parallel_for(
        tbb::blocked_range2d<int>(0, H, kShadeTile, 0, W, kShadeTile), [&](const auto& tile) {
            TexelShader::Scratch scratch;
            for (int y = tile.rows().begin(); y < tile.rows().end(); ++y)
                for (int x = tile.cols().begin(); x < tile.cols().end(); ++x) {
                    const TracedPixel& p = pixels[size_t(y) * size_t(W) + size_t(x)];
                    if (!p.hit || p.irradiance <= 0) continue;
                    float* out = &image.at(x, y, 0);
                    const TexelShader::LightContraction* lc = contracted[size_t(p.face)];
                    const float lod =
                        mipmaps_ ? texture_lod(pixels.data(), W, H, x, y, tex_w, tex_h) : 0.0f;
                    if (mode == ShadeMode::Naive)
                        shader_.shade_reference(p.u, p.v, p.view, p.light, out);
                    else if (lc)
                        shader_.shade(*lc, p.u, p.v, p.view, out, scratch, lod);
                    else
                        shader_.shade(p.u, p.v, p.view, p.light, out, scratch, lod);
                    for (int c = 0; c < C; ++c) out[c] *= p.irradiance;
                }
        });
    t.shade = seconds_since(start);
    if (timings) *timings = t;
    return image;
}

PinholeCamera orbit_camera(const ShapeScene& scene, Degrees theta, Degrees phi, double vfov_deg,
                           int width, int height) {
    PinholeCamera c;
    c.width = width;
    c.height = height;
    c.vfov_deg = vfov_deg;
    c.target = Vector3f::Zero();
    const Vector3f dir = world_direction(theta, phi);
    // Straight down the axis, +z cannot be "up": use the direction towards phi instead.
    c.up = std::abs(theta.value) < 1e-3 ? world_direction(Degrees(90), phi) : Vector3f(0, 0, 1);
    const Vector3f f = -dir, r = f.cross(c.up).normalized(), u = r.cross(f);
    const double ty = std::tan(0.5 * vfov_deg * std::numbers::pi / 180) / 1.05;
    const double tx = ty * width / height;
    const Vector3f h = half_extent(scene.shape());
    auto fits = [&](double distance) {
        const Vector3f eye = dir * float(distance);
        for (int k = 0; k < 8; ++k) {
            const Vector3f corner((k & 1 ? 1 : -1) * h.x(), (k & 2 ? 1 : -1) * h.y(),
                                  (k & 4 ? 1 : -1) * h.z());
            const Vector3f q = corner - eye;
            const double z = q.dot(f);
            if (z <= 0 || std::abs(q.dot(r)) > tx * z || std::abs(q.dot(u)) > ty * z) return false;
        }
        return true;
    };
    // The nearest distance that fits (monotone along the ray from the centre): bisection.
    double lo = 0, hi = 2 * scene.bounding_radius() + 1;
    while (!fits(hi)) hi *= 2;
    for (int i = 0; i < 40; ++i) (fits(0.5 * (lo + hi)) ? hi : lo) = 0.5 * (lo + hi);
    c.eye = dir * float(hi);
    return c;
}

SceneLight orbit_light(const ShapeScene& scene, Degrees theta, Degrees phi, bool point) {
    SceneLight l;
    l.direction = world_direction(theta, phi);
    l.directional = !point;
    if (point) {
        const float distance = float(3 * scene.bounding_radius());
        l.position = l.direction * distance;
        l.intensity = distance * distance;
    }
    return l;
}

double auto_exposure(const Image& frame) {
    std::vector<float> peaks;
    const int C = frame.channels();
    for (size_t p = 0; p < frame.pixel_count(); ++p) {
        const float* v = frame.data() + p * size_t(C);
        const float m = *std::max_element(v, v + C);
        if (m > 0) peaks.push_back(m);
    }
    if (peaks.empty()) return 1;
    const size_t k = std::min(peaks.size() - 1, size_t(0.99 * double(peaks.size())));
    std::nth_element(peaks.begin(), peaks.begin() + long(k), peaks.end());
    return 0.9 / double(peaks[k]);
}

double auto_exposure(const std::vector<Image>& frames) {
    double e = 0;
    for (const Image& f : frames) {
        const double fe = auto_exposure(f);
        e = e == 0 ? fe : std::min(e, fe);
    }
    return e == 0 ? 1 : e;
}

namespace {

/// The shape and the frame size the options give.
struct Setup {
    Shape shape;
    int width = 0, height = 0;
};

/// Throws InputError naming the field for any bad option.
Setup checked_setup(const AnimateOptions& o) {
    Setup setup;
    Shape& shape = setup.shape;
    shape.kind = parse_shape_kind(o.shape, "shape");
    shape.capped = !o.open;
    shape.tiles_per_unit = o.tiles_per_unit;
    if (shape.kind == ShapeKind::Box) shape.size = 1.5;
    if (o.frames <= 0)
        throw InputError("frames", fmt::format("{} is not a positive frame count", o.frames));
    if (o.orbit != "camera" && o.orbit != "light" && o.orbit != "both")
        throw InputError("orbit", fmt::format("'{}' is not camera, light or both", o.orbit));
    if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384)
        throw InputError("size",
                         fmt::format("{}x{} must lie in 1x1 .. 16384x16384", o.width, o.height));
    setup.width = o.width;
    setup.height = o.height;
    if (!(o.fov_deg > 0 && o.fov_deg < 179))
        throw InputError("fov_deg", fmt::format("{} degrees must lie in (0, 179)", o.fov_deg));
    if (!(o.tiles_per_unit > 0 && o.tiles_per_unit < 1e6))
        throw InputError("tiles_per_unit",
                         fmt::format("{} must be a positive number below 1e6", o.tiles_per_unit));
    for (const auto& [value, field] : {std::pair{o.camera_theta_deg, "camera_theta_deg"},
                                       std::pair{o.light_theta_deg, "light_theta_deg"}})
        if (!(value >= 0 && value <= 90))
            throw InputError(field, fmt::format("{} degrees must lie in [0, 90]", value));
    if (o.exposure && !(*o.exposure > 0 && std::isfinite(*o.exposure)))
        throw InputError("exposure", fmt::format("{} is not a positive number", *o.exposure));
    if (o.fps < 1 || o.fps > 100)
        throw InputError("fps", fmt::format("{} must lie in [1, 100]", o.fps));
    return setup;
}

/// Removes the frames of an earlier run (a longer one would mix with these): the folder
/// keeps one sequence.
void remove_old_frames(const std::filesystem::path& dir) {
    for (const auto& f : std::filesystem::directory_iterator(dir)) {
        const std::string name = f.path().filename().string(), ext = f.path().extension().string();
        if (name.rfind("frame_", 0) == 0 && (ext == ".png" || ext == ".exr"))
            std::filesystem::remove(f.path());
    }
}

/// Camera and light of each frame: whichever orbits turns once about the axis over the run.
struct Orbit {
    const ShapeScene& scene;
    const AnimateOptions& o;
    std::pair<PinholeCamera, SceneLight> at(int frame, int width, int height) const {
        const double turn = 360.0 * frame / o.frames;
        const bool camera_moves = o.orbit != "light", light_moves = o.orbit != "camera";
        return {orbit_camera(scene, Degrees(o.camera_theta_deg),
                             Degrees(o.camera_phi_deg + (camera_moves ? turn : 0)), o.fov_deg,
                             width, height),
                orbit_light(scene, Degrees(o.light_theta_deg),
                            Degrees(o.light_phi_deg + (light_moves ? turn : 0)), o.point_light)};
    }
};

/// auto_exposure of four quarter-size previews spread over the orbit.
double preview_exposure(const FrameRenderer& renderer, const Orbit& orbit,
                        const TraceOptions& trace, int width, int height) {
    std::vector<Image> previews;
    for (int q = 0; q < 4; ++q) {
        const auto [camera, light] =
            orbit.at(q * orbit.o.frames / 4, std::max(1, width / 4), std::max(1, height / 4));
        previews.push_back(renderer.render(camera, light, trace));
    }
    return auto_exposure(previews);
}

}  // namespace

AnimateResult run_animate(const AnimateOptions& o) {
    const auto start = std::chrono::steady_clock::now();
    const auto [shape, width, height] = checked_setup(o);
    const TensorTexture model = read_ttex(o.model);
    const ShapeScene scene(shape);
    const TexelShader shader(model);
    const FrameRenderer renderer(scene, shader);
    std::filesystem::create_directories(o.out);
    remove_old_frames(o.out);

    const Orbit orbit{scene, o};
    // Shadows only matter where the shape can shadow itself: the open tube's inside.
    const TraceOptions trace{shape.kind == ShapeKind::Cylinder && o.open, true};
    AnimateResult result;
    result.exposure =
        o.exposure ? *o.exposure : preview_exposure(renderer, orbit, trace, width, height);
    std::vector<std::vector<uint8_t>> gif_frames;
    ProgressBar progress("animating", size_t(o.frames), o.quiet);
    for (int i = 0; i < o.frames; ++i) {
        const auto [camera, light] = orbit.at(i, width, height);
        const Image frame = renderer.render(camera, light, trace);
        std::vector<uint8_t> srgb = to_srgb8(rgb_channels(frame), float(result.exposure));
        result.frames.push_back(frame_path(o.out / "frame_####.png", i, o.frames));
        write_png8(result.frames.back(), width, height, 3, srgb);
        if (o.exr) {
            result.exr_frames.push_back(frame_path(o.out / "frame_####.exr", i, o.frames));
            write_image(
                result.exr_frames.back(), frame,
                {{"btf:frame", i}, {"btf:shape", std::string(shape_kind_name(shape.kind))}});
        }
        gif_frames.push_back(std::move(srgb));
        progress.advance();
    }
    progress.finish();
    result.gif = o.out / "animation.gif";
    write_animated_gif(result.gif, width, height, gif_frames, o.fps);
    result.seconds = seconds_since(start);
    return result;
}

}  // namespace btf
