#include "rig/kinematics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace btf {

namespace {

// Below this polar angle (degrees) an azimuth has no physical meaning.
constexpr double kPoleDeg = 1e-9;
// Slack for limit checks and duplicate detection, degrees.
constexpr double kTolDeg = 1e-9;

// Axis targets are snapped to 1e-9 degree: far below any controller's resolution, and the
// schedule shows 30 rather than 30.000000000000057.
// (Dividing by 1e9 gives the double nearest the decimal; multiplying by 1e-9 does not.)
double snap(double deg) {
    return std::round(deg * 1e9) / 1e9;
}

// Every angle equivalent to `deg` (mod 360) inside [lo, hi], ascending.
std::vector<double> equivalents_in(double deg, double lo, double hi) {
    std::vector<double> out;
    double first = deg + 360.0 * std::ceil((lo - kTolDeg - deg) / 360.0);
    for (double v = first; v <= hi + kTolDeg; v += 360.0) out.push_back(std::clamp(v, lo, hi));
    return out;
}

// Multiples of `step` inside [lo, hi]: the candidates for a free axis.
std::vector<double> grid_in(double lo, double hi, double step) {
    std::vector<double> out;
    for (double k = std::ceil(lo / step); k * step <= hi + kTolDeg; k += 1) out.push_back(k * step);
    if (out.empty()) out.push_back(lo);
    return out;
}

// A tilt axis reaching polar angle theta: +theta at the nominal azimuth, -theta on the far
// side (azimuth + 180). Returns (tilt, world-azimuth offset) options inside the limits.
std::vector<std::pair<double, double>> tilt_options(const AxisSpec& axis, double theta_deg) {
    std::vector<std::pair<double, double>> out;
    if (axis.contains(theta_deg, kTolDeg))
        out.push_back({std::clamp(theta_deg, axis.min_deg, axis.max_deg), 0.0});
    if (theta_deg > kPoleDeg && axis.contains(-theta_deg, kTolDeg))
        out.push_back({std::clamp(-theta_deg, axis.min_deg, axis.max_deg), 180.0});
    return out;
}

}  // namespace

AxisPositions home_positions(const RigModel& rig) {
    AxisPositions p;
    for (Axis a : kAllAxes) p[a] = rig.axis(a).home_deg;
    return p;
}

std::array<double, kAxisCount> axis_delta(const AxisPositions& from, const AxisPositions& to) {
    std::array<double, kAxisCount> d;
    for (int i = 0; i < kAxisCount; ++i) d[i] = to.deg[i] - from.deg[i];
    return d;
}

double move_time(const RigModel& rig, const AxisPositions& from, const AxisPositions& to) {
    auto d = axis_delta(from, to);
    auto dyn = rig.dynamics();
    return coordinated_move_time(d, dyn);
}

bool at_pole(const Direction& d) {
    return d.theta_deg().value < kPoleDeg;
}

ViewLight forward_kinematics(const RigModel& rig, const AxisPositions& p) {
    auto direction = [&](double tilt, double world_azimuth) {
        double theta = std::abs(tilt);
        double phi = world_azimuth + (tilt < 0 ? 180.0 : 0.0) - p[Axis::Turntable];
        return Direction::from_spherical(Degrees(theta), Degrees(wrap_degrees_360(phi)));
    };
    return {direction(p[Axis::CameraTilt], rig.camera_azimuth_deg),
            direction(p[Axis::LightTilt], p[Axis::LightAzimuth])};
}

std::vector<AxisPositions> inverse_kinematics(const RigModel& rig, const ViewLight& target,
                                              const IkOptions& options) {
    const AxisSpec& tt = rig.axis(Axis::Turntable);
    const AxisSpec& la = rig.axis(Axis::LightAzimuth);
    double theta_v = target.view.theta_deg().value, phi_v = target.view.phi_deg().value;
    double theta_l = target.light.theta_deg().value, phi_l = target.light.phi_deg().value;
    bool view_free = theta_v < kPoleDeg, light_free = theta_l < kPoleDeg;

    std::vector<AxisPositions> out;
    for (auto [cam_tilt, cam_offset] : tilt_options(rig.axis(Axis::CameraTilt), theta_v)) {
        // The sample azimuth phi_v must face the camera: phi_v + tau = camera azimuth.
        std::vector<double> taus = view_free
                                       ? grid_in(tt.min_deg, tt.max_deg, options.free_step_deg)
                                       : equivalents_in(rig.camera_azimuth_deg + cam_offset - phi_v,
                                                        tt.min_deg, tt.max_deg);
        for (double tau : taus) {
            for (auto [light_tilt, light_offset] :
                 tilt_options(rig.axis(Axis::LightTilt), theta_l)) {
                std::vector<double> lambdas =
                    light_free ? grid_in(la.min_deg, la.max_deg, options.free_step_deg)
                               : equivalents_in(phi_l + tau + light_offset, la.min_deg, la.max_deg);
                for (double lambda : lambdas) {
                    AxisPositions p;
                    p[Axis::Turntable] = snap(tau);
                    p[Axis::CameraTilt] = snap(cam_tilt);
                    p[Axis::LightAzimuth] = snap(lambda);
                    p[Axis::LightTilt] = snap(light_tilt);
                    bool dup = std::any_of(out.begin(), out.end(), [&](const AxisPositions& q) {
                        for (int i = 0; i < kAxisCount; ++i)
                            if (std::abs(q.deg[i] - p.deg[i]) > kTolDeg) return false;
                        return true;
                    });
                    if (!dup) out.push_back(p);
                }
            }
        }
    }
    return out;
}

std::string to_string(const AxisPositions& p) {
    return fmt::format("turntable={:.3f} camera_tilt={:.3f} light_azimuth={:.3f} light_tilt={:.3f}",
                       p[Axis::Turntable], p[Axis::CameraTilt], p[Axis::LightAzimuth],
                       p[Axis::LightTilt]);
}

double separation_deg(const ViewLight& pair) {
    return pair.view.angle_to(pair.light).degrees().value;
}

std::optional<std::string> separation_problem(const RigModel& rig, const ViewLight& pair) {
    double sep = separation_deg(pair);
    if (sep >= rig.min_separation_deg - kTolDeg) return std::nullopt;
    return fmt::format(
        "camera and light {:.2f} deg apart, below the rig's minimum separation of "
        "{:g} deg",
        sep, rig.min_separation_deg);
}

}  // namespace btf
