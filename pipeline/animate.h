// `btf animate`: a TensorTexture mapped onto a plane, cylinder or box, ray traced with
// Embree under a moving camera and/or light. Every pixel gets its own local view and light
// directions in the surface's tangent frame and the model is evaluated there (TexelShader);
// frames go to numbered sRGB PNGs (and optionally linear EXRs) plus an animated GIF preview.
#pragma once

#include <array>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "fitting/texel_shader.h"
#include "simulator/shape_scene.h"

namespace btf {

/// How a frame's pixels are evaluated.
enum class ShadeMode {
    Fast,          ///< direction tables, texel-major basis, light contracted per flat face
    FullPerPixel,  ///< direction tables and texel-major basis, full Rv·Rl contraction per pixel
    Naive,         ///< per-pixel triangulation weights and the image-major basis (reference)
};

/// Wall time of one frame's phases (seconds).
struct FrameTimings {
    double trace = 0, contract = 0, shade = 0;
    int hits = 0;
    double total() const { return trace + contract + shade; }
};

/// Renders frames of one shape with one model: ray tracing (ShapeScene) then shading
/// (TexelShader). Thread-safe; parallel over rows with oneTBB; the result does not depend on
/// the thread count.
class FrameRenderer {
  public:
    /// Keeps references to both, which must outlive the renderer. Without mipmaps every
    /// lookup reads the full-resolution texture (minified frames alias).
    FrameRenderer(const ShapeScene& scene, const TexelShader& shader, bool mipmaps = true);

    /// A linear image (the model's channels) of camera.width × camera.height; pixels that
    /// miss the shape are 0. Radiance = model value × the light's irradiance there.
    Image render(const PinholeCamera& camera, const SceneLight& light,
                 const TraceOptions& trace = {}, ShadeMode mode = ShadeMode::Fast,
                 FrameTimings* timings = nullptr) const;

  private:
    const ShapeScene& scene_;
    const TexelShader& shader_;
    bool mipmaps_ = true;
    // Working memory kept between frames (one frame at a time; each is parallel inside).
    mutable std::mutex mutex_;
    mutable std::vector<TracedPixel> pixels_;
    mutable std::array<TexelShader::LightContraction, kFaceCount> contractions_;
};

/// log2 of the footprint of pixel (x, y) of a traced frame (width × height) in texels of
/// a tex_width × tex_height texture: the longer of its uv steps to the horizontal and the
/// vertical neighbour on the same face (a step across the cylinder's seam taken modulo one
/// tile); 0 where it has no such neighbour.
float texture_lod(const TracedPixel* pixels, int width, int height, int x, int y, int tex_width,
                  int tex_height);

/// A camera on a sphere about the shape, looking at its centre with +z up, seen from
/// `theta` off the shape's axis at azimuth `phi`, at the distance where the shape's bounding
/// box just fits the frame (5 % margin).
PinholeCamera orbit_camera(const ShapeScene& scene, Degrees theta, Degrees phi, double vfov_deg,
                           int width, int height);

/// A light from direction (theta, phi): directional (irradiance 1), or a point light at
/// three bounding radii with its intensity set for irradiance 1 at the centre.
SceneLight orbit_light(const ShapeScene& scene, Degrees theta, Degrees phi, bool point);

struct AnimateOptions {
    std::filesystem::path model;
    std::filesystem::path out = "frames";
    std::string shape = "plane";  ///< plane | cylinder | box
    int frames = 36;
    std::string orbit = "light";    ///< camera | light | both
    int width = 640, height = 480;  ///< image size in pixels, each in [1, 16384]
    double fov_deg = 30;
    double camera_theta_deg = 45, camera_phi_deg = -65;
    double light_theta_deg = 45, light_phi_deg = -20;
    double tiles_per_unit = 2;
    bool open = false;  ///< cylinder without caps (its inside shows, shadowed)
    bool point_light = false;
    bool exr = false;  ///< also write linear half-float EXR frames
    /// Linear scale before sRGB; default: auto_exposure of four quarter-size previews spread
    /// over the orbit.
    std::optional<double> exposure;
    int fps = 12;
    bool quiet = false;
};

struct AnimateResult {
    std::vector<std::filesystem::path> frames;  ///< the PNGs
    std::vector<std::filesystem::path> exr_frames;
    std::filesystem::path gif;
    double exposure = 1;
    double seconds = 0;
};

/// The exposure that puts the 99th percentile of the brightest channel of the lit pixels
/// at 0.9 (so highlights keep a little headroom and a mostly dark frame is not blown up
/// by noise); 1 if nothing is lit.
double auto_exposure(const Image& frame);
/// The smallest auto_exposure of several frames: one exposure for a whole sequence, set by
/// its brightest frame, so the sequence does not flicker and no frame is blown out.
double auto_exposure(const std::vector<Image>& frames);

/// Checks every option (throws InputError naming its field), reads the model, renders the frames
/// into options.out (frame_0000.png ..., animation.gif) with a progress bar on stderr.
AnimateResult run_animate(const AnimateOptions& options);

}  // namespace btf
