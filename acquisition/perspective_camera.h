// PerspectiveSimCamera: the simulated real camera as a Camera for the capture runner. For
// each sample it places the camera and lamp by the rig's kinematics (with the camera model's
// mounting errors and a seeded lamp drift), takes an automatically bracketed exposure series
// of the sample plate, and processes it like a real capture (perspective_capture.h): the
// dataset receives the rectified, white-reference-normalised texture and, as the achieved
// directions, the view and light measured from the plate's pose. A capture whose plate
// cannot be found or measured fails with the reason, so the sample is recorded missing.
#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "acquisition/camera.h"
#include "acquisition/perspective_capture.h"
#include "rig/rig_model.h"

namespace btf {

struct PerspectiveSimOptions {
    std::string surface = "coins";
    std::string camera_model = "default";
    /// The model the captures are processed with (a calibrated camera.yaml); empty: the
    /// simulated camera's own, as if calibration were perfect.
    std::string processing_model;
    int size = 256;  ///< rectified width in texels
    int spp = 4;     ///< rays per sensor pixel
    bool shadows = true;
    double lamp_drift = 0.05;  ///< lamp intensity varies by up to +- this between captures
    /// Faults of a worn or badly set up rig, which the processing must notice (a missing
    /// sample with the reason, never a wrong one): markers painted over or scratched on the
    /// simulated plate (the processing expects the intact one), a lens out of focus
    /// (Gaussian sigma, px), and the plate slipped off the turntable's axis (mm along the
    /// plate's x).
    PlateDamage plate_damage;
    double defocus_px = 0;
    double plate_slip_mm = 0;
};

/// What one capture measured, beside the truth the simulator knows.
struct MeasuredSample {
    uint64_t sample_index = 0;
    Direction view, light;            ///< measured (pose; rig light in the measured frame)
    Direction true_view, true_light;  ///< the true pose's
    Direction commanded_view, commanded_light;
    double reprojection_rms_px = 0;
};

class PerspectiveSimCamera : public Camera {
  public:
    /// Throws InputError for a bad surface spec, camera model or options.
    PerspectiveSimCamera(const PerspectiveSimOptions& options, RigModel rig);
    ~PerspectiveSimCamera() override;
    std::string description() const override;
    Image capture(const CaptureRequest& request) override;
    /// The texture and the directions measured from the plate's pose (the light from the
    /// rig's light axes in the measured plate frame): what the dataset records as achieved.
    CameraShot capture_measured(const CaptureRequest& request) override;
    bool concurrent() const override { return true; }

    int width() const { return width_; }
    int height() const { return height_; }
    /// The whole result of one capture, for the pipeline's report and tests.
    ProcessedCapture capture_processed(const CaptureRequest& request,
                                       CameraPlacement* truth = nullptr,
                                       std::vector<ExposureFrame>* series = nullptr) const;

    /// Every successful capture's measured and true directions so far, by sample index.
    std::vector<MeasuredSample> measurements() const;

  private:
    PerspectiveSimOptions options_;
    mutable std::mutex mutex_;
    mutable std::vector<MeasuredSample> measured_;
    RigModel rig_;
    CameraModel camera_;
    Surface surface_;
    SamplePlate plate_;
    std::unique_ptr<PerspectiveRenderer> renderer_;
    std::unique_ptr<CaptureProcessor> processor_;  // with the processing camera model
    int width_ = 0, height_ = 0;
};

}  // namespace btf
