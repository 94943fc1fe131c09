// Radiometry of a perspective capture: the lens' vignetting divided out (flat field from
// the camera model), and the lamp normalised away with the white reference patch: its
// measured radiance gives the lamp's irradiance at this capture (drift cancels), and the
// inverse-square law from the lamp's position (rig kinematics, in the measured plate frame)
// carries it to every texel (falloff cancels). The result is radiance per unit irradiance,
// as the ideal renderer produces with irradiance 1.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "acquisition/rectification.h"
#include "core/image.h"
#include "simulator/camera_model.h"
#include "simulator/sample_plate.h"

namespace btf {

/// Divides each pixel by the camera model's vignetting factor, in place.
void correct_vignetting(Image& frame, const CameraModel& camera);

/// The lamp's irradiance at the plate centre (facing it) from the white patch's radiance:
/// L = albedo / pi * cos(theta_i) * E0 * |lamp|^2 / |lamp - patch|^2. Nullopt (with the
/// reason in `problem`) when the patch is not fully in view or not lit.
std::optional<double> white_reference_irradiance(const Image& radiance, const Intrinsics& k,
                                                 const PlatePose& pose, const SamplePlate& plate,
                                                 const Eigen::Vector3d& lamp_position,
                                                 std::string* problem = nullptr);

/// Divides rectified texels of `region` by the lamp's irradiance there (E0 times the
/// inverse-square falloff from `lamp_position`), in place.
void normalise_by_lamp(Image& rectified, const PlateRect& region,
                       const Eigen::Vector3d& lamp_position, double irradiance_at_centre);

}  // namespace btf
