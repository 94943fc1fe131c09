// Renderer: rectified orthographic captures of a heightfield surface under a directional
// (or small area) light, on Embree. Texel (x, y) shows what the camera sees along the view
// direction through base-plane point (x, y), so parallax and self-occlusion are real.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/direction.h"
#include "core/image.h"
#include "simulator/random.h"
#include "simulator/scene.h"
#include "simulator/sensor.h"
#include "simulator/surface.h"

namespace btf {

struct RenderOptions {
    /// Image width in texels; the height follows the surface tile's aspect ratio.
    int size = 256;
    /// Stratified samples per texel.
    int spp = 4;
    /// A shadow ray per hit; off, every front-facing point is lit.
    bool shadows = true;
    /// Irradiance on a surface facing the light.
    double irradiance = 1.0;
    /// Angular radius of the lamp in degrees; 0 is a directional light (hard shadows).
    double light_radius_deg = 0.0;
    /// One bounce of interreflection (diffusely sampled) on top of direct light.
    bool interreflection = false;
    /// Sensor noise and quantisation applied to the radiance image.
    std::optional<SensorModel> sensor;
    /// Trace primary rays as packets of 8 (rtcIntersect8) rather than one by one.
    bool packets = true;
};

/// Ray counts of one render, for benchmarks.
struct RenderStats {
    uint64_t primary = 0, shadow = 0, bounce = 0, missed = 0;
    uint64_t rays() const { return primary + shadow + bounce; }
};

/// Checks the options; throws InputError naming the option.
void validate(const RenderOptions& options);

class Renderer {
  public:
    /// Builds the Embree scene for `surface` once; throws InputError for bad options.
    Renderer(const Surface& surface, const RenderOptions& options);

    /// Renders one RGB float capture. Thread-safe; parallel over tiles with oneTBB, and the
    /// same for any thread count: each texel's samples are seeded from (seed, texel).
    /// Throws InputError when the view or light lies below the horizon.
    Image render(const Direction& view, const Direction& light, uint64_t seed,
                 RenderStats* stats = nullptr) const;

    int image_width() const { return image_width_; }
    int image_height() const { return image_height_; }
    const Surface& surface() const { return surface_; }
    const RenderOptions& options() const { return options_; }
    const HeightfieldScene& scene() const { return *scene_; }

  private:
    struct Frame;
    /// Direct light at a hit before its shadow test: unshadowed radiance and shadow ray.
    struct LightSample {
        Rgb radiance;
        Eigen::Vector3f origin, direction;
    };
    void render_tile(const Frame& frame, int x0, int y0, int x1, int y1, Image& image,
                     RenderStats& stats) const;
    bool sample_light(const Frame& frame, const SurfaceHit& hit, const Eigen::Vector3f& wo,
                      Rng& rng, LightSample& out) const;
    Rgb material_brdf(const SurfaceHit& hit, const Eigen::Vector3f& wi,
                      const Eigen::Vector3f& wo) const;
    Rgb bounce_light(const Frame& frame, const SurfaceHit& hit, Rng& rng, RenderStats& stats) const;

    Surface surface_;
    RenderOptions options_;
    std::unique_ptr<HeightfieldScene> scene_;
    int image_width_ = 0, image_height_ = 0;
};

}  // namespace btf
