#include "simulator/renderer.h"

#include <fmt/format.h>
#include <pmmintrin.h>
#include <tbb/blocked_range2d.h>
#include <tbb/parallel_for.h>
#include <xmmintrin.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <numeric>
#include <vector>

#include "core/error.h"
#include "simulator/reflectance.h"

namespace btf {

using Eigen::Vector3f;

namespace {
constexpr float kPi = float(std::numbers::pi);
constexpr int kTile = 32;
// A rectified view needs the ray through the base plane to rise; closer to the horizon
// the capture degenerates.
constexpr double kMinCosTheta = 1e-3;

Vector3f to_vec(const Direction& d) {
    return Vector3f(float(d.x()), float(d.y()), float(d.z()));
}

/// An orthonormal basis (t, b) completing unit vector n (Duff et al. 2017).
void basis(const Vector3f& n, Vector3f& t, Vector3f& b) {
    float sign = std::copysign(1.0f, n.z());
    float a = -1.0f / (sign + n.z());
    float c = n.x() * n.y() * a;
    t = Vector3f(1 + sign * n.x() * n.x() * a, sign * c, -sign * n.x());
    b = Vector3f(c, sign + n.y() * n.y() * a, -n.y());
}

/// Sub-texel sample positions: a jittered grid for square counts, N-rooks otherwise.
void stratified_positions(int spp, Rng& rng, std::vector<Eigen::Vector2f>& out) {
    out.resize(size_t(spp));
    int m = int(std::lround(std::sqrt(double(spp))));
    if (m * m == spp) {
        for (int k = 0; k < spp; ++k) {
            float u = rng.uniform(), v = rng.uniform();
            out[size_t(k)] =
                Eigen::Vector2f((float(k % m) + u) / float(m), (float(k / m) + v) / float(m));
        }
        return;
    }
    std::vector<int> perm(static_cast<size_t>(spp));
    std::iota(perm.begin(), perm.end(), 0);
    for (int k = spp - 1; k > 0; --k)
        std::swap(perm[size_t(k)], perm[rng.next_u32() % uint32_t(k + 1)]);
    for (int k = 0; k < spp; ++k) {
        float u = rng.uniform(), v = rng.uniform();
        out[size_t(k)] =
            Eigen::Vector2f((float(k) + u) / float(spp), (float(perm[size_t(k)]) + v) / float(spp));
    }
}

void check_direction(const Direction& d, const char* what) {
    if (!d.in_upper_hemisphere())
        throw InputError(what, fmt::format("direction ({}) is below the horizon", d.to_string()));
}
}  // namespace

struct Renderer::Frame {
    Vector3f view, light;  // unit, pointing away from the surface
    Vector3f light_t, light_b;
    float cos_lamp = 1, lamp_weight = 1;  // cone of the area lamp, irradiance per sample
    uint64_t seed = 0;
};

void validate(const RenderOptions& o) {
    if (o.size < 1 || o.size > 65536)
        throw InputError("size", fmt::format("{} must lie in [1, 65536]", o.size));
    if (o.spp < 1 || o.spp > 4096)
        throw InputError("spp", fmt::format("{} must lie in [1, 4096]", o.spp));
    if (!std::isfinite(o.irradiance) || o.irradiance < 0)
        throw InputError("irradiance",
                         fmt::format("{} must be a finite number >= 0", o.irradiance));
    if (!(o.light_radius_deg >= 0 && o.light_radius_deg <= 45))
        throw InputError("light radius",
                         fmt::format("{} degrees must lie in [0, 45]", o.light_radius_deg));
    if (o.sensor) validate(*o.sensor);
}

Renderer::Renderer(const Surface& surface, const RenderOptions& options)
    : surface_(surface), options_(options) {
    validate(options_);
    scene_ = std::make_unique<HeightfieldScene>(surface_.field);
    image_width_ = options_.size;
    image_height_ = std::max(1, int(std::lround(double(options_.size) * surface_.field.height() /
                                                surface_.field.width())));
}

bool Renderer::sample_light(const Frame& f, const SurfaceHit& hit, const Vector3f& wo, Rng& rng,
                            LightSample& out) const {
    Vector3f wi = f.light;
    if (f.cos_lamp < 1) {
        // Uniform over the lamp's cone; its radiance makes the irradiance E when facing it.
        float cos_t = 1 - rng.uniform() * (1 - f.cos_lamp);
        float sin_t = std::sqrt(std::max(0.0f, 1 - cos_t * cos_t));
        float phi = 2 * kPi * rng.uniform();
        wi = (f.light_t * (sin_t * std::cos(phi)) + f.light_b * (sin_t * std::sin(phi)) +
              f.light * cos_t)
                 .normalized();
    }
    float cos_i = hit.normal.dot(wi);
    if (cos_i <= 0 || f.lamp_weight <= 0) return false;
    Rgb brdf = material_brdf(hit, wi, wo);
    float s = cos_i * f.lamp_weight;
    out.radiance = {brdf[0] * s, brdf[1] * s, brdf[2] * s};
    out.origin = scene_->lift(hit.position);
    out.direction = wi;
    return true;
}

Rgb Renderer::material_brdf(const SurfaceHit& hit, const Vector3f& wi, const Vector3f& wo) const {
    const Heightfield& field = surface_.field;
    size_t cell = field.cell_of(hit.position.x(), hit.position.y());
    uint8_t lobe = field.lobe_of(cell);
    return evaluate_brdf(field.albedo_of(cell), lobe ? &field.lobe(lobe) : nullptr, hit.normal, wi,
                         wo);
}

Rgb Renderer::bounce_light(const Frame& f, const SurfaceHit& hit, Rng& rng,
                           RenderStats& stats) const {
    // One bounce: a cosine-weighted direction about the normal (pdf cos/pi), so the
    // estimate f * L * cos / pdf is f * L * pi.
    Vector3f t, b;
    basis(hit.normal, t, b);
    float u1 = rng.uniform(), u2 = rng.uniform();
    float r = std::sqrt(u1), phi = 2 * kPi * u2;
    Vector3f w = (t * (r * std::cos(phi)) + b * (r * std::sin(phi)) +
                  hit.normal * std::sqrt(std::max(0.0f, 1 - u1)))
                     .normalized();
    ++stats.bounce;
    auto second = scene_->intersect(scene_->lift(hit.position), w);
    LightSample incoming;
    if (!second || !sample_light(f, *second, -w, rng, incoming)) return {0, 0, 0};
    if (options_.shadows) {
        ++stats.shadow;
        if (scene_->occluded(incoming.origin, incoming.direction)) return {0, 0, 0};
    }
    Rgb brdf = material_brdf(hit, w, f.view);
    return {brdf[0] * kPi * incoming.radiance[0], brdf[1] * kPi * incoming.radiance[1],
            brdf[2] * kPi * incoming.radiance[2]};
}

void Renderer::render_tile(const Frame& f, int x0, int y0, int x1, int y1, Image& image,
                           RenderStats& stats) const {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    const int spp = options_.spp;
    const float sx = float(surface_.field.width()) / float(image_width_);
    const float sy = float(surface_.field.height()) / float(image_height_);
    const Vector3f down = -f.view;

    struct Sample {
        int x;
        Vector3f origin;
        uint64_t texel_seed;
    };
    struct Pending {
        LightSample light;
        int x;
    };
    std::vector<Eigen::Vector2f> positions;
    std::vector<Sample> samples;
    std::vector<std::optional<SurfaceHit>> hits;
    std::vector<Pending> pending;
    std::vector<Rgb> sums;
    samples.reserve(size_t(x1 - x0) * size_t(spp));
    hits.reserve(samples.capacity());
    pending.reserve(samples.capacity());
    RayPacket8 packet;
    for (int y = y0; y < y1; ++y) {
        // A row's primary rays are generated, traced (as packets), shaded up to the shadow
        // test, and the shadow rays traced (as packets) in turn.
        samples.clear();
        for (int x = x0; x < x1; ++x) {
            uint64_t texel_seed =
                hash_combine(f.seed, uint64_t(y) * uint64_t(image_width_) + uint64_t(x));
            Rng rng(texel_seed);
            stratified_positions(spp, rng, positions);
            for (const auto& p : positions) {
                // Row 0 is the top of the image; texture y points up.
                Vector3f base((float(x) + p.x()) * sx, (float(image_height_ - y) - p.y()) * sy,
                              0.0f);
                samples.push_back({x, scene_->primary_origin(base, f.view), texel_seed});
            }
        }
        hits.resize(samples.size());
        if (options_.packets) {
            for (size_t k = 0; k < samples.size(); k += 8) {
                packet.count = int(std::min<size_t>(8, samples.size() - k));
                for (int q = 0; q < packet.count; ++q) {
                    packet.origins[q] = samples[k + size_t(q)].origin;
                    packet.directions[q] = down;
                }
                scene_->intersect(packet, &hits[k]);
            }
        } else {
            for (size_t k = 0; k < samples.size(); ++k)
                hits[k] = scene_->intersect(samples[k].origin, down);
        }
        stats.primary += samples.size();

        sums.assign(size_t(x1 - x0), Rgb{0, 0, 0});
        auto add = [&](int x, const Rgb& l) {
            Rgb& s = sums[size_t(x - x0)];
            for (int c = 0; c < 3; ++c) s[c] += l[c];
        };
        pending.clear();
        const bool stochastic_shading = f.cos_lamp < 1 || options_.interreflection;
        const Rng unused_rng(0);
        for (size_t k = 0; k < samples.size(); ++k) {
            if (!hits[k]) {
                ++stats.missed;
                continue;
            }
            int x = samples[k].x;
            // Only the lamp and the bounce draw random numbers at the hit.
            Rng rng = stochastic_shading
                          ? Rng(hash_combine(samples[k].texel_seed, k % size_t(spp) + 1))
                          : unused_rng;
            LightSample light;
            if (sample_light(f, *hits[k], f.view, rng, light)) {
                if (options_.shadows)
                    pending.push_back({light, x});
                else
                    add(x, light.radiance);
            }
            if (options_.interreflection) add(x, bounce_light(f, *hits[k], rng, stats));
        }
        stats.shadow += pending.size();
        if (options_.packets) {
            bool blocked[8];
            for (size_t k = 0; k < pending.size(); k += 8) {
                packet.count = int(std::min<size_t>(8, pending.size() - k));
                for (int q = 0; q < packet.count; ++q) {
                    packet.origins[q] = pending[k + size_t(q)].light.origin;
                    packet.directions[q] = pending[k + size_t(q)].light.direction;
                }
                scene_->occluded(packet, blocked);
                for (int q = 0; q < packet.count; ++q)
                    if (!blocked[q])
                        add(pending[k + size_t(q)].x, pending[k + size_t(q)].light.radiance);
            }
        } else {
            for (const Pending& p : pending)
                if (!scene_->occluded(p.light.origin, p.light.direction))
                    add(p.x, p.light.radiance);
        }
        for (int x = x0; x < x1; ++x)
            for (int c = 0; c < 3; ++c) image.at(x, y, c) = sums[size_t(x - x0)][c] / float(spp);
    }
}

Image Renderer::render(const Direction& view, const Direction& light, uint64_t seed,
                       RenderStats* stats) const {
    check_direction(view, "view");
    check_direction(light, "light");
    if (view.cos_theta() < kMinCosTheta)
        throw InputError("view", fmt::format("direction ({}) is too close to the horizon for a "
                                             "rectified capture",
                                             view.to_string()));
    Frame f;
    f.view = to_vec(view);
    f.light = to_vec(light);
    f.seed = seed;
    basis(f.light, f.light_t, f.light_b);
    f.lamp_weight = float(options_.irradiance);
    if (options_.light_radius_deg > 0) {
        // A uniform lamp of angular radius a gives irradiance pi L sin²a along its axis;
        // sampled uniformly over its solid angle 2 pi (1 - cos a), each sample carries
        // E * 2 / (1 + cos a).
        double a = options_.light_radius_deg * std::numbers::pi / 180.0;
        f.cos_lamp = float(std::cos(a));
        f.lamp_weight = float(options_.irradiance * 2.0 / (1.0 + std::cos(a)));
    }

    Image image(image_width_, image_height_, 3);
    std::atomic<uint64_t> primary{0}, shadow{0}, bounce{0}, missed{0};
    tbb::parallel_for(tbb::blocked_range2d<int>(0, image_height_, kTile, 0, image_width_, kTile),
                      [&](const tbb::blocked_range2d<int>& r) {
                          RenderStats local;
                          render_tile(f, r.cols().begin(), r.rows().begin(), r.cols().end(),
                                      r.rows().end(), image, local);
                          primary += local.primary;
                          shadow += local.shadow;
                          bounce += local.bounce;
                          missed += local.missed;
                      });
    if (options_.sensor) apply_sensor(image, *options_.sensor, hash_combine(seed, 0x5e4505));
    if (stats) {
        stats->primary += primary;
        stats->shadow += shadow;
        stats->bounce += bounce;
        stats->missed += missed;
    }
    return image;
}

}  // namespace btf
