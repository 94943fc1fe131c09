// PerspectiveRenderer: what a real camera records of the sample plate. Rays leave each
// sensor pixel through the distorted lens (camera_model.h), meet the plate in perspective
// and are shaded by a point lamp with inverse-square falloff: inside the plate's window the
// heightfield is traced on Embree with shadows (the renderer's scene), elsewhere the printed
// frame (markers, white patch) is Lambertian, integrated over the pixel with its own (denser)
// stratified rays; a defocused lens blurs the result. expose() then
// applies vignetting, exposure, the dark offset, shot and read noise, clipping at full well,
// quantisation and the output encoding, as the camera's firmware would.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "core/image.h"
#include "simulator/camera_model.h"
#include "simulator/sample_plate.h"
#include "simulator/scene.h"
#include "simulator/sensor_rays.h"
#include "simulator/surface.h"

namespace btf {

/// Where the camera is, in the plate frame (mm): x_camera = rotation * (x_plate - centre),
/// with OpenCV's camera axes (x right, y down, z forward).
struct CameraPose {
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
    Eigen::Vector3d centre = Eigen::Vector3d(0, 0, 600);
};

/// A pose at `centre` looking at the plate origin, the image's "down" along `down_hint`
/// (projected off the optical axis), then turned by small extra rotations (degrees: pan
/// about the camera's y, tilt about x, roll about z) as a mount might.
CameraPose look_at_origin(const Eigen::Vector3d& centre, const Eigen::Vector3d& down_hint,
                          double pan_deg = 0, double tilt_deg = 0, double roll_deg = 0);

/// The point lamp: position in the plate frame (mm) and irradiance at the plate centre when
/// facing it (lamp_irradiance times the drift of this capture).
struct LampState {
    Eigen::Vector3d position = Eigen::Vector3d(0, 0, 1500);
    double irradiance = 1.0;
};

/// Irradiance scale of the lamp at plate point p (inverse square from the lamp, relative to
/// the plate centre), times its irradiance: the light a surface facing the lamp receives.
double lamp_irradiance_at(const LampState& lamp, const Eigen::Vector3d& p);

struct PerspectiveRenderOptions {
    int spp = 4;  ///< stratified rays per pixel
    bool shadows = true;
    /// A lens out of focus: the image blurred by a Gaussian of this sigma (pixels); 0: sharp.
    double defocus_px = 0;
    /// Rays per pixel for the printed frame (at least `spp`): a sensor integrates its pixel,
    /// and the flat print costs little to integrate well, so the marker and chessboard edges
    /// the pose rests on are not left to the few rays the heightfield can afford.
    int frame_spp = 16;
};

class PerspectiveRenderer {
  public:
    /// `surface` may be null for a plate without a window (a calibration board). The
    /// surface's tile fills the window: one texel is window width / tile width mm.
    PerspectiveRenderer(const Surface* surface, SamplePlate plate, const Intrinsics& intrinsics,
                        const PerspectiveRenderOptions& options = {});
    ~PerspectiveRenderer();

    /// Radiance reaching each pixel (RGB), before the lens' vignetting and the sensor.
    /// Deterministic in `seed`; parallel over rows.
    Image render(const CameraPose& pose, const LampState& lamp, uint64_t seed) const;

    const SamplePlate& plate() const { return plate_; }
    const Intrinsics& intrinsics() const { return intrinsics_; }
    /// The undistorted rays through the sensor's pixels (the true lens).
    const SensorRays& rays() const { return rays_; }

  private:
    const Surface* surface_;
    SamplePlate plate_;
    Intrinsics intrinsics_;
    PerspectiveRenderOptions options_;
    std::unique_ptr<HeightfieldScene> scene_;
    double texel_mm_ = 1;
    SensorRays rays_;
};

/// One frame as the sensor reports it: values in [0, 1] of full scale (linear DN, or the
/// 8-bit sRGB code / 255 for an sRGB camera). `exposure` is relative: radiance 1 with no
/// vignetting fills the well at exposure 1. Deterministic in `seed`.
Image expose(const Image& radiance, const CameraModel& camera, double exposure, uint64_t seed);

}  // namespace btf
