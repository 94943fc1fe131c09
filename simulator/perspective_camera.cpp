#include "simulator/perspective_camera.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/srgb.h"
#include "simulator/random.h"
#include "simulator/reflectance.h"

namespace btf {

using Eigen::Vector2d;
using Eigen::Vector3d;
using Eigen::Vector3f;

namespace {
constexpr double kInvPi = 1.0 / std::numbers::pi;

double radians(double deg) {
    return deg * std::numbers::pi / 180.0;
}

/// Poisson variate: exact for small means, normal beyond (as simulator/sensor.cpp).
double poisson(Rng& rng, double mean) {
    if (mean <= 0) return 0;
    if (mean > 64) return std::max(0.0, std::round(mean + std::sqrt(mean) * rng.normal()));
    double limit = std::exp(-mean), p = rng.uniform_double();
    int n = 0;
    while (p > limit) {
        p *= rng.uniform_double();
        ++n;
    }
    return n;
}
}  // namespace

CameraPose look_at_origin(const Vector3d& centre, const Vector3d& down_hint, double pan_deg,
                          double tilt_deg, double roll_deg) {
    Vector3d z = (-centre).normalized();
    Vector3d y = down_hint - z * z.dot(down_hint);
    if (y.norm() < 1e-9) y = Vector3d::UnitX() - z * z.x();
    y.normalize();
    Vector3d x = y.cross(z);
    Eigen::Matrix3d r;
    r.row(0) = x;
    r.row(1) = y;
    r.row(2) = z;
    Eigen::Matrix3d mount = (Eigen::AngleAxisd(radians(roll_deg), Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(radians(tilt_deg), Vector3d::UnitX()) *
                             Eigen::AngleAxisd(radians(pan_deg), Vector3d::UnitY()))
                                .toRotationMatrix();
    return {mount * r, centre};
}

double lamp_irradiance_at(const LampState& lamp, const Vector3d& p) {
    return lamp.irradiance * lamp.position.squaredNorm() / (lamp.position - p).squaredNorm();
}

PerspectiveRenderer::PerspectiveRenderer(const Surface* surface, SamplePlate plate,
                                         const Intrinsics& intrinsics,
                                         const PerspectiveRenderOptions& options)
    : surface_(surface),
      plate_(std::move(plate)),
      intrinsics_(intrinsics),
      options_(options),
      rays_(intrinsics) {
    if (options_.spp < 1 || options_.spp > 1024)
        throw InputError("spp", fmt::format("{} must lie in [1, 1024]", options_.spp));
    if (options_.frame_spp < 1 || options_.frame_spp > 1024)
        throw InputError("frame spp", fmt::format("{} must lie in [1, 1024]", options_.frame_spp));
    if (!(options_.defocus_px >= 0 && options_.defocus_px <= 100))
        throw InputError("defocus", fmt::format("{} px must lie in [0, 100]", options_.defocus_px));
    if (surface_) {
        if (!plate_.window) throw InputError("plate", "a surface needs a plate with a window");
        scene_ = std::make_unique<HeightfieldScene>(surface_->field);
        texel_mm_ = (plate_.window->x1 - plate_.window->x0) / surface_->field.width();
    }
}

PerspectiveRenderer::~PerspectiveRenderer() = default;

Image PerspectiveRenderer::render(const CameraPose& pose, const LampState& lamp,
                                  uint64_t seed) const {
    const int w = intrinsics_.width, h = intrinsics_.height;
    // Two stratified grids per pixel: the pixel's integral is the window's part plus the
    // frame's, each estimated from its own rays (unbiased: a ray counts only for its part).
    auto side = [](int spp) { return std::max(1, int(std::lround(std::sqrt(double(spp))))); };
    const int m = side(options_.spp), mf = std::max(m, side(options_.frame_spp));
    Image image(w, h, 3);
    const Eigen::Matrix3d to_plate = pose.rotation.transpose();
    const PlateRect window = plate_.window.value_or(PlateRect{});
    // Where the ray through sensor point (su, sv) meets the plate plane, and its direction.
    auto cast = [&](double su, double sv, Vector3d& base, Vector3d& d) {
        Vector2d xy = rays_.at(su, sv);
        d = (to_plate * Vector3d(xy.x(), xy.y(), 1.0)).normalized();
        if (d.z() >= -1e-9) return false;
        double t = -pose.centre.z() / d.z();
        if (t <= 0) return false;
        base = pose.centre + t * d;
        return true;
    };
    tbb::parallel_for(0, h, [&](int v) {
        for (int u = 0; u < w; ++u) {
            Rng rng(hash_combine(seed, uint64_t(v) * uint64_t(w) + uint64_t(u)));
            double pixel[3] = {0, 0, 0};
            Vector3d base, d;
            if (surface_) {
                // Inside the window: the periodic heightfield, in texel units.
                double sum[3] = {0, 0, 0};
                for (int s = 0; s < m * m; ++s) {
                    double su = u - 0.5 + (s % m + rng.uniform_double()) / m;
                    double sv = v - 0.5 + (s / m + rng.uniform_double()) / m;
                    if (!cast(su, sv, base, d) || !window.contains(base.x(), base.y())) continue;
                    Vector3d wi = (lamp.position - base).normalized();
                    double e = lamp_irradiance_at(lamp, base);
                    Vector3f bt(float((base.x() - window.x0) / texel_mm_),
                                float((base.y() - window.y0) / texel_mm_), 0.0f);
                    Vector3f df = d.cast<float>();
                    auto hit = scene_->intersect(scene_->primary_origin(bt, -df), df);
                    if (!hit) continue;
                    Vector3f wif = wi.cast<float>();
                    float cos_i = hit->normal.dot(wif);
                    if (cos_i <= 0) continue;
                    if (options_.shadows && scene_->occluded(scene_->lift(hit->position), wif))
                        continue;
                    const Heightfield& f = surface_->field;
                    size_t cell = f.cell_of(hit->position.x(), hit->position.y());
                    uint8_t lobe = f.lobe_of(cell);
                    Rgb brdf = evaluate_brdf(f.albedo_of(cell), lobe ? &f.lobe(lobe) : nullptr,
                                             hit->normal, wif, -df);
                    for (int c = 0; c < 3; ++c) sum[c] += brdf[size_t(c)] * cos_i * e;
                }
                for (int c = 0; c < 3; ++c) pixel[c] += sum[c] / (m * m);
            }
            // The printed frame, Lambertian.
            double frame = 0;
            for (int s = 0; s < mf * mf; ++s) {
                double su = u - 0.5 + (s % mf + rng.uniform_double()) / mf;
                double sv = v - 0.5 + (s / mf + rng.uniform_double()) / mf;
                if (!cast(su, sv, base, d) || (surface_ && window.contains(base.x(), base.y())))
                    continue;
                double a = plate_.albedo_at(base.x(), base.y());
                double cos_i = (lamp.position - base).normalized().z();
                if (a <= 0 || cos_i <= 0) continue;
                frame += a * kInvPi * cos_i * lamp_irradiance_at(lamp, base);
            }
            for (int c = 0; c < 3; ++c) image.at(u, v, c) = float(pixel[c] + frame / (mf * mf));
        }
    });
    if (options_.defocus_px > 0) {
        cv::Mat pixels(h, w, CV_32FC3, image.data()), blurred;
        cv::GaussianBlur(pixels, blurred, cv::Size(0, 0), options_.defocus_px, options_.defocus_px,
                         cv::BORDER_REPLICATE);
        blurred.copyTo(pixels);
    }
    return image;
}

Image expose(const Image& radiance, const CameraModel& camera, double exposure, uint64_t seed) {
    if (!(exposure > 0) || !std::isfinite(exposure))
        throw InputError("exposure", fmt::format("{} must be a positive number", exposure));
    const SensorOptics& s = camera.sensor;
    const Intrinsics& k = camera.intrinsics;
    const double well = s.full_well_electrons;
    const double levels = s.bits > 0 ? std::ldexp(1.0, s.bits) - 1 : 0;
    Image out(radiance.width(), radiance.height(), radiance.channels());
    tbb::parallel_for(0, radiance.height(), [&](int y) {
        for (int x = 0; x < radiance.width(); ++x) {
            double vig = vignetting(k, s, x, y);
            for (int c = 0; c < radiance.channels(); ++c) {
                Rng rng(hash_combine(seed, radiance.index(x, y, c)));
                double signal = std::max(0.0, double(radiance.at(x, y, c))) * vig * exposure;
                double e = poisson(rng, signal * well) + s.black_level * well +
                           s.read_noise_electrons * rng.normal();
                double dn = std::clamp(e / well, 0.0, 1.0);
                if (s.encoding == PixelEncoding::Srgb8)
                    dn = std::round(linear_to_srgb(float(dn)) * 255.0) / 255.0;
                else if (levels > 0)
                    dn = std::round(dn * levels) / levels;
                out.at(x, y, c) = float(dn);
            }
        }
    });
    return out;
}

}  // namespace btf
