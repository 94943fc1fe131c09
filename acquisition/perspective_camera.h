// PerspectiveSimCamera: the simulated real camera as a Camera for the capture runner. For
// each sample it places the camera and lamp by the rig's kinematics (with the camera model's
// mounting errors and a seeded lamp drift), takes an automatically bracketed exposure series
// of the sample plate, and processes it like a real capture (perspective_capture.h): the
// dataset receives the rectified, white-reference-normalised texture. A capture whose plate
// cannot be found or measured fails with the reason, so the sample is recorded missing.
#pragma once

#include <memory>
#include <string>

#include "acquisition/camera.h"
#include "acquisition/perspective_capture.h"
#include "rig/rig_model.h"

namespace btf {

struct PerspectiveSimOptions {
    std::string surface = "coins";
    std::string camera_model = "default";
    int size = 256;  ///< rectified width in texels
    int spp = 4;     ///< rays per sensor pixel
    bool shadows = true;
    double lamp_drift = 0.05;  ///< lamp intensity varies by up to +- this between captures
};

class PerspectiveSimCamera : public Camera {
  public:
    /// Throws InputError for a bad surface spec, camera model or options.
    PerspectiveSimCamera(const PerspectiveSimOptions& options, RigModel rig);
    ~PerspectiveSimCamera() override;
    std::string description() const override;
    Image capture(const CaptureRequest& request) override;
    bool concurrent() const override { return true; }

    int width() const { return width_; }
    int height() const { return height_; }
    /// The whole result of one capture, for the pipeline's report and tests.
    ProcessedCapture capture_processed(const CaptureRequest& request,
                                       CameraPlacement* truth = nullptr,
                                       std::vector<ExposureFrame>* series = nullptr) const;

  private:
    PerspectiveSimOptions options_;
    RigModel rig_;
    CameraModel camera_;
    Surface surface_;
    SamplePlate plate_;
    std::unique_ptr<PerspectiveRenderer> renderer_;
    int width_ = 0, height_ = 0;
};

}  // namespace btf
