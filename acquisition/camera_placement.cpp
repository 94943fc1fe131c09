#include "acquisition/camera_placement.h"

#include <cmath>
#include <numbers>

#include "simulator/random.h"

namespace btf {

namespace {
Eigen::Vector3d vec(const Direction& d) {
    return {d.x(), d.y(), d.z()};
}
}  // namespace

Direction light_in_plate(const AxisPositions& axes, double turntable_deg) {
    double tilt = axes[Axis::LightTilt];
    double phi = axes[Axis::LightAzimuth] + (tilt < 0 ? 180.0 : 0.0) - turntable_deg;
    return Direction::from_spherical(Degrees(std::abs(tilt)), Degrees(wrap_degrees_360(phi)));
}

CameraPlacement place_camera(const RigModel& rig, const CameraModel& camera,
                             const AxisPositions& commanded, uint64_t seed, double lamp_drift) {
    const RigGeometry& g = camera.rig;
    Rng rng(hash_combine(seed, 0xca3e7a));
    CameraPlacement out;
    out.true_axes = commanded;
    out.true_axes[Axis::CameraTilt] += g.tilt_offset_deg + g.axis_jitter_deg * rng.normal();
    out.true_axes[Axis::Turntable] += g.turntable_offset_deg + g.axis_jitter_deg * rng.normal();
    out.truth = forward_kinematics(rig, out.true_axes);
    // The arm's tangent (direction of increasing tilt) is the image's "down".
    double tilt = out.true_axes[Axis::CameraTilt];
    double theta = std::abs(tilt) * std::numbers::pi / 180.0;
    double phi =
        (rig.camera_azimuth_deg + (tilt < 0 ? 180.0 : 0.0) - out.true_axes[Axis::Turntable]) *
        std::numbers::pi / 180.0;
    Eigen::Vector3d tangent(std::cos(theta) * std::cos(phi), std::cos(theta) * std::sin(phi),
                            -std::sin(theta));
    out.camera = look_at_origin(g.camera_distance_mm * vec(out.truth.view), tangent,
                                g.camera_pan_deg, g.camera_tilt_deg, g.camera_roll_deg);
    // The optical centre sits on the arm; the mount turns the camera about it, so the true
    // view direction is the centre's.
    out.lamp.position = g.lamp_distance_mm * vec(out.truth.light);
    out.lamp.irradiance = g.lamp_irradiance * lamp_drift;
    return out;
}

}  // namespace btf
