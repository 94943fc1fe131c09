#include "acquisition/radiometry.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace btf {

void correct_vignetting(Image& frame, const CameraModel& camera) {
    for (int y = 0; y < frame.height(); ++y)
        for (int x = 0; x < frame.width(); ++x) {
            float v = float(vignetting(camera.intrinsics, camera.sensor, x, y));
            for (int c = 0; c < frame.channels(); ++c) frame.at(x, y, c) /= v;
        }
}

namespace {
double falloff(const Eigen::Vector3d& lamp, const Eigen::Vector3d& p) {
    return lamp.squaredNorm() / (lamp - p).squaredNorm();
}
}  // namespace

std::optional<double> white_reference_irradiance(const Image& radiance, const Intrinsics& k,
                                                 const PlatePose& pose, const SamplePlate& plate,
                                                 const Eigen::Vector3d& lamp,
                                                 std::string* problem) {
    auto fail = [&](std::string why) -> std::optional<double> {
        if (problem) *problem = std::move(why);
        return std::nullopt;
    };
    if (!plate.white_patch) return fail("the plate has no white reference patch");
    // The patch's inner part (a margin against blur at its edges), on a small grid.
    PlateRect r = *plate.white_patch;
    double mx = 0.2 * (r.x1 - r.x0), my = 0.2 * (r.y1 - r.y0);
    PlateRect inner{r.x0 + mx, r.y0 + my, r.x1 - mx, r.y1 - my};
    constexpr int kGrid = 8;
    Rectified patch = rectify(radiance, k, pose, inner, kGrid, kGrid);
    double sum = 0;
    int n = 0;
    for (int j = 0; j < kGrid; ++j)
        for (int i = 0; i < kGrid; ++i) {
            if (patch.mask.at(i, j, 0) < 0.5) continue;
            Eigen::Vector3d p(inner.x0 + (i + 0.5) / kGrid * (inner.x1 - inner.x0),
                              inner.y1 - (j + 0.5) / kGrid * (inner.y1 - inner.y0), 0);
            double cos_i = (lamp - p).normalized().z();
            if (cos_i <= 0.02) continue;
            double lum = 0;
            for (int c = 0; c < patch.image.channels(); ++c) lum += patch.image.at(i, j, c);
            lum /= patch.image.channels();
            sum += lum * std::numbers::pi / (plate.white_albedo * cos_i * falloff(lamp, p));
            ++n;
        }
    if (n < kGrid * kGrid / 2)
        return fail(fmt::format("the white reference patch is not in view ({} of {} samples)", n,
                                kGrid * kGrid));
    double e0 = sum / n;
    if (!(e0 > 0)) return fail("the white reference patch is dark: the lamp is off or blocked");
    return e0;
}

void normalise_by_lamp(Image& img, const PlateRect& region, const Eigen::Vector3d& lamp,
                       double e0) {
    const double tx = (region.x1 - region.x0) / img.width(),
                 ty = (region.y1 - region.y0) / img.height();
    for (int j = 0; j < img.height(); ++j)
        for (int i = 0; i < img.width(); ++i) {
            Eigen::Vector3d p(region.x0 + (i + 0.5) * tx, region.y1 - (j + 0.5) * ty, 0);
            float s = float(1.0 / (e0 * falloff(lamp, p)));
            for (int c = 0; c < img.channels(); ++c) img.at(i, j, c) *= s;
        }
}

}  // namespace btf
