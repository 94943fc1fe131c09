#include "simulator/sensor_rays.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace btf {

Eigen::Vector2d undistort_normalised(const Intrinsics& k, double xd, double yd) {
    double x = xd, y = yd;
    for (int it = 0; it < 50; ++it) {
        auto d = distort(k, x, y);
        double ex = d[0] - xd, ey = d[1] - yd;
        x -= ex;
        y -= ey;
        if (std::abs(ex) + std::abs(ey) < 1e-12) break;
    }
    return {x, y};
}

SensorRays::SensorRays(const Intrinsics& k) : k_(k) {
    if (k.width < 1 || k.height < 1)
        throw InputError("intrinsics",
                         fmt::format("the sensor is {} x {} pixels", k.width, k.height));
    if (!(k.fx > 0) || !(k.fy > 0))
        throw InputError("intrinsics.fx/fy", fmt::format("{} and {} must be positive", k.fx, k.fy));
    const int w = k.width, h = k.height;
    corners_.resize(size_t(w + 1) * size_t(h + 1));
    tbb::parallel_for(0, h + 1, [&](int v) {
        for (int u = 0; u <= w; ++u)
            corners_[size_t(v) * size_t(w + 1) + size_t(u)] =
                undistort_normalised(k, (u - 0.5 - k.cx) / k.fx, (v - 0.5 - k.cy) / k.fy);
    });
}

Eigen::Vector2d SensorRays::at(double u, double v) const {
    // The grid holds pixel corners, at half-integer coordinates.
    const double fu = std::clamp(u + 0.5, 0.0, double(k_.width) - 1e-9);
    const double fv = std::clamp(v + 0.5, 0.0, double(k_.height) - 1e-9);
    const int iu = int(fu), iv = int(fv);
    const double a = fu - iu, b = fv - iv;
    return (1 - b) * ((1 - a) * corner(iu, iv) + a * corner(iu + 1, iv)) +
           b * ((1 - a) * corner(iu, iv + 1) + a * corner(iu + 1, iv + 1));
}

}  // namespace btf
