// Camera: what the capture runner photographs with. One implementation renders with the
// simulator (simulated_camera.h), one runs an external command for real hardware
// (command_camera.h); the runner only sees this interface.
#pragma once

#include <atomic>
#include <cstdint>
#include <optional>
#include <string>

#include "core/direction.h"
#include "core/error.h"
#include "core/image.h"

namespace btf {

/// One exposure the runner asks for.
struct CaptureRequest {
    int step = 0;                   ///< position in the schedule (0-based)
    int view = 0, light = 0;        ///< sampling ids
    Direction view_dir, light_dir;  ///< what the rig actually reached (sample frame)
    /// The dataset's seed and the pair's index (view * lights + light): simulated cameras
    /// derive the sample's seed from them, so any order or resumption gives the same image.
    uint64_t seed = 0, sample_index = 0;
    /// Set by the runner when the user asked to stop now: a camera that waits on something
    /// slow should give up and throw CaptureAbandoned.
    const std::atomic<bool>* abandon = nullptr;
};

/// A capture that failed but may succeed if tried again (timeout, non-zero exit, no file).
class CameraError : public Error {
  public:
    explicit CameraError(const std::string& message) : Error(message) {}
};

/// The capture was given up because the user asked to stop; the sample is not recorded.
class CaptureAbandoned : public Error {
  public:
    CaptureAbandoned() : Error("capture abandoned on request") {}
};

/// The directions a camera measured for its own capture (the perspective path: from the
/// plate's pose in the image), in the sample frame.
struct MeasuredDirections {
    Direction view, light;
};

/// One capture and, when the camera measures them, the directions it was really taken at:
/// the dataset records those as achieved (beside the requested ones) instead of what the
/// rig's kinematics say.
struct CameraShot {
    Image image;
    std::optional<MeasuredDirections> measured;
};

class Camera {
  public:
    virtual ~Camera() = default;
    /// A one-line description recorded in the dataset ("simulated: coins:seed=7 256px 4spp").
    virtual std::string description() const = 0;
    /// Takes one image (linear float). Throws CameraError for a failure worth retrying.
    virtual Image capture(const CaptureRequest& request) = 0;
    /// capture() plus the measured directions; the default measures nothing.
    virtual CameraShot capture_measured(const CaptureRequest& request) {
        return {capture(request), std::nullopt};
    }
    /// True when capture() may be called from several threads at once (render-only mode).
    virtual bool concurrent() const { return false; }
};

}  // namespace btf
