#include "acquisition/perspective_camera.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "rig/kinematics.h"
#include "simulator/random.h"

namespace btf {

PerspectiveSimCamera::PerspectiveSimCamera(const PerspectiveSimOptions& o, RigModel rig)
    : options_(o),
      rig_(std::move(rig)),
      camera_(load_camera_model(o.camera_model)),
      surface_(make_surface(o.surface)),
      plate_(make_sample_plate()) {
    if (o.size < 4 || o.size > 4096)
        throw InputError("size", fmt::format("{} must lie in [4, 4096]", o.size));
    if (!(o.lamp_drift >= 0 && o.lamp_drift < 0.5))
        throw InputError("lamp drift", fmt::format("{} must lie in [0, 0.5)", o.lamp_drift));
    if (!(std::abs(o.plate_slip_mm) <= 1000))
        throw InputError("plate slip",
                         fmt::format("{} mm must lie within +-1000", o.plate_slip_mm));
    renderer_ = std::make_unique<PerspectiveRenderer>(
        &surface_, damage_plate(plate_, o.plate_damage), camera_.intrinsics,
        PerspectiveRenderOptions{o.spp, o.shadows, o.defocus_px});
    width_ = o.size;
    height_ = std::max(
        1, int(std::lround(double(o.size) * surface_.field.height() / surface_.field.width())));
    processor_ = std::make_unique<CaptureProcessor>(
        o.processing_model.empty() ? camera_ : load_camera_model(o.processing_model), plate_, rig_,
        width_, height_);
}

PerspectiveSimCamera::~PerspectiveSimCamera() = default;

std::string PerspectiveSimCamera::description() const {
    return fmt::format(
        "simulated-perspective: {} camera={} {}x{} f={:.0f}px size={} spp={} shadows={}",
        surface_.spec, camera_.name, camera_.intrinsics.width, camera_.intrinsics.height,
        camera_.intrinsics.fx, options_.size, options_.spp, options_.shadows ? "on" : "off");
}

ProcessedCapture PerspectiveSimCamera::capture_processed(
    const CaptureRequest& r, CameraPlacement* truth, std::vector<ExposureFrame>* series_out) const {
    auto ik = inverse_kinematics(rig_, {r.view_dir, r.light_dir});
    if (ik.empty())
        throw CameraError(fmt::format("the rig cannot reach view ({}) light ({})",
                                      r.view_dir.to_string(), r.light_dir.to_string()));
    const AxisPositions& axes = ik.front();
    const uint64_t seed = sample_seed(r.seed, r.sample_index);
    Rng rng(hash_combine(seed, 0x1a3b));
    double drift = 1 + options_.lamp_drift * (2 * rng.uniform_double() - 1);
    CameraPlacement placement = place_camera(rig_, camera_, axes, seed, drift);
    if (options_.plate_slip_mm != 0) {
        // The turntable's axis (the world origin the camera aims at) is off the plate's centre.
        const Eigen::Vector3d slip(options_.plate_slip_mm, 0, 0);
        placement.camera.centre += slip;
        placement.lamp.position += slip;
        placement.truth = {Direction(placement.camera.centre.x(), placement.camera.centre.y(),
                                     placement.camera.centre.z()),
                           Direction(placement.lamp.position.x(), placement.lamp.position.y(),
                                     placement.lamp.position.z())};
    }
    std::vector<ExposureFrame> series = take_series(*renderer_, camera_, placement, {}, seed);
    ProcessedCapture p = processor_->process(series, axes);
    if (p.problem.empty()) {
        std::lock_guard lock(mutex_);
        measured_.push_back({r.sample_index, p.view, p.light, placement.truth.view,
                             placement.truth.light, r.view_dir, r.light_dir,
                             p.pose->reprojection_rms_px});
    }
    if (truth) *truth = placement;
    if (series_out) *series_out = std::move(series);
    return p;
}

Image PerspectiveSimCamera::capture(const CaptureRequest& r) {
    return std::move(capture_measured(r).image);
}

CameraShot PerspectiveSimCamera::capture_measured(const CaptureRequest& r) {
    ProcessedCapture p = capture_processed(r);
    if (!p.problem.empty()) throw CameraError(p.problem);
    return {std::move(p.texture), MeasuredDirections{p.view, p.light}};
}

}  // namespace btf

namespace btf {
std::vector<MeasuredSample> PerspectiveSimCamera::measurements() const {
    std::lock_guard lock(mutex_);
    std::vector<MeasuredSample> out = measured_;
    std::sort(out.begin(), out.end(), [](const MeasuredSample& a, const MeasuredSample& b) {
        return a.sample_index < b.sample_index;
    });
    return out;
}
}  // namespace btf
