#include "acquisition/perspective_capture.h"

#include <fmt/format.h>

#include "acquisition/radiometry.h"
#include "rig/rig_model.h"
#include "simulator/random.h"

namespace btf {

std::vector<ExposureFrame> take_series(const PerspectiveRenderer& renderer,
                                       const CameraModel& camera, const CameraPlacement& placement,
                                       const SeriesOptions& options, uint64_t seed) {
    Image radiance = renderer.render(placement.camera, placement.lamp, hash_combine(seed, 1));
    Image black(radiance.width(), radiance.height(), radiance.channels());
    std::vector<ExposureFrame> series;
    uint64_t k = 0;
    auto take = [&](double t) {
        ExposureFrame f;
        f.exposure = t;
        f.frame = expose(radiance, camera, t, hash_combine(seed, 100 + 2 * k));
        f.dark = expose(black, camera, t, hash_combine(seed, 101 + 2 * k));
        ++k;
        series.push_back(std::move(f));
        return clipped_fraction(series.back().frame);
    };
    if (!options.exposures.empty()) {
        for (double t : options.exposures) take(t);
    } else {
        std::vector<double> ts = bracket_exposures(take, options.bracket);
        take(ts.back());  // bracket_exposures leaves the long one to the caller
    }
    return series;
}

std::vector<Image> response_series(const CameraModel& camera, const std::vector<double>& exposures,
                                   uint64_t seed) {
    const RigModel rig = load_rig("arm4");
    const Surface surface = make_surface("corn:size=64");
    PerspectiveRenderer renderer(&surface, make_sample_plate(), camera.intrinsics, {4, true});
    AxisPositions axes;
    axes[Axis::CameraTilt] = 30;
    axes[Axis::Turntable] = 35;
    axes[Axis::LightTilt] = 40;
    axes[Axis::LightAzimuth] = 200;
    SeriesOptions o;
    o.exposures = exposures;
    std::vector<Image> frames;
    for (ExposureFrame& f :
         take_series(renderer, camera, place_camera(rig, camera, axes, seed), o, seed))
        frames.push_back(std::move(f.frame));
    return frames;
}

CaptureProcessor::CaptureProcessor(CameraModel camera, SamplePlate plate, RigModel rig, int width,
                                   int height, const HdrMergeOptions& merge)
    : camera_(std::move(camera)),
      plate_(std::move(plate)),
      rig_(std::move(rig)),
      width_(width),
      height_(height),
      merge_(merge),
      lens_(camera_.intrinsics) {}

ProcessedCapture process_capture(const std::vector<ExposureFrame>& series,
                                 const CameraModel& camera, const SamplePlate& plate,
                                 const RigModel& rig, const AxisPositions& commanded, int width,
                                 int height, const HdrMergeOptions& merge) {
    return CaptureProcessor(camera, plate, rig, width, height, merge).process(series, commanded);
}

ProcessedCapture CaptureProcessor::process(const std::vector<ExposureFrame>& series,
                                           const AxisPositions& commanded) const {
    ProcessedCapture out;
    // An sRGB camera's codes are linearised with its calibrated response (camera.yaml), or
    // the nominal sRGB curve until it has one.
    const CameraResponse nominal = srgb_response();
    HdrMergeOptions merge_with = merge_;
    if (camera_.sensor.encoding == PixelEncoding::Srgb8 && !merge_with.response)
        merge_with.response = camera_.response.empty() ? &nominal : &camera_.response;
    out.hdr = merge_exposures(series, merge_with);
    if (out.hdr.clipped_fraction > 0.05) {
        out.problem = fmt::format(
            "{:.1f} % of the frame is clipped in every exposure: the series is overexposed",
            100 * out.hdr.clipped_fraction);
        return out;
    }
    correct_vignetting(out.hdr.radiance, camera_);
    PoseResult pose = estimate_plate_pose(out.hdr.radiance, plate_, lens_);
    if (!pose.pose) {
        out.problem = "plate not found: " + pose.problem;
        return out;
    }
    out.pose = pose.pose;
    out.view = pose.pose->view();
    // Near the pole the camera's azimuth says nothing about the turntable: trust its axis.
    double turntable = out.view.theta_deg().value < 3
                           ? commanded[Axis::Turntable]
                           : pose.pose->turntable_deg(rig_.camera_azimuth_deg);
    out.light = light_in_plate(commanded, turntable);
    Eigen::Vector3d lamp =
        camera_.rig.lamp_distance_mm * Eigen::Vector3d(out.light.x(), out.light.y(), out.light.z());
    std::string why;
    auto e0 = white_reference_irradiance(out.hdr.radiance, camera_.intrinsics, *pose.pose, plate_,
                                         lamp, &why);
    if (!e0) {
        out.problem = why;
        return out;
    }
    out.lamp_irradiance = *e0;
    if (!plate_.window) {
        out.problem = "the plate has no sample window";
        return out;
    }
    Rectified r =
        rectify(out.hdr.radiance, camera_.intrinsics, *pose.pose, *plate_.window, width_, height_);
    out.filter_samples = r.samples;
    double valid = 0;
    for (float m : r.mask.values()) valid += m;
    if (valid < 0.5 * double(r.mask.size())) {
        out.problem = fmt::format("the sample window is mostly out of view ({:.0f} % of texels)",
                                  100 * valid / double(r.mask.size()));
        return out;
    }
    normalise_by_lamp(r.image, *plate_.window, lamp, *e0);
    out.texture = std::move(r.image);
    out.mask = std::move(r.mask);
    return out;
}

}  // namespace btf
