// Camera placement: where the rig's axes really put the perspective camera and the lamp
// around the sample plate. The commanded axes plus the camera model's mounting errors and a
// per-capture jitter (seeded) give the true pose; arm4's kinematics (rig/kinematics.h) then
// place the camera on the tilt arm at its distance, aimed at the plate, and the lamp on its
// arm, both in the plate frame (the turntable turns the plate).
#pragma once

#include <cstdint>

#include "rig/kinematics.h"
#include "simulator/camera_model.h"
#include "simulator/perspective_camera.h"

namespace btf {

struct CameraPlacement {
    AxisPositions true_axes;
    CameraPose camera;  ///< the true camera pose in the plate frame
    LampState lamp;     ///< the true lamp (drift included)
    ViewLight truth;    ///< directions from the plate centre to the true camera and lamp
};

/// The true placement for commanded axes; `lamp_drift` scales the lamp (1: none).
CameraPlacement place_camera(const RigModel& rig, const CameraModel& camera,
                             const AxisPositions& commanded, uint64_t seed,
                             double lamp_drift = 1.0);

/// The light direction in the plate frame from the rig's light axes and a measured
/// turntable angle (the plate's rotation as the camera sees it).
Direction light_in_plate(const AxisPositions& commanded, double turntable_deg);

}  // namespace btf
