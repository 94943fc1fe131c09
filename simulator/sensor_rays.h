// SensorRays: the undistorted normalised ray (x/z, y/z) through every pixel corner of a
// camera's sensor, computed once for its intrinsics (inverting the Brown-Conrady lens takes
// an iteration per point; a frame's worth costs tens of milliseconds), and bilinear between
// the corners: the lens is smooth on the scale of a pixel. The simulated camera traces its
// rays from it and the plate's alignment fits along them, so one grid serves every frame.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "simulator/camera_model.h"

namespace btf {

/// Inverts distort(): the normalised undistorted coordinates whose distorted image is
/// (xd, yd), by fixed-point iteration (it converges for the mild lenses of a rig).
Eigen::Vector2d undistort_normalised(const Intrinsics& k, double xd, double yd);

class SensorRays {
  public:
    /// Throws btf::InputError for a sensor without pixels or a non-positive focal length.
    explicit SensorRays(const Intrinsics& k);

    const Intrinsics& intrinsics() const { return k_; }
    /// The ray through the corner between pixels (i - 1, j - 1) and (i, j): sensor point
    /// (i - 0.5, j - 0.5), for 0 <= i <= width and 0 <= j <= height.
    const Eigen::Vector2d& corner(int i, int j) const {
        return corners_[size_t(j) * size_t(k_.width + 1) + size_t(i)];
    }
    /// The ray through sensor point (u, v), pixel centres at integers (OpenCV's convention);
    /// points off the sensor take the nearest edge's.
    Eigen::Vector2d at(double u, double v) const;

  private:
    Intrinsics k_;
    std::vector<Eigen::Vector2d> corners_;
};

}  // namespace btf
