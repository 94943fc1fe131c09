// CaptureJob: everything a `btf capture` run needs to be repeated or resumed, stored as
// DIR/capture.yaml (format btfkit.capture/1) beside the dataset, with its input files
// (sampling or schedule) copied into DIR/inputs/ so a resume reads exactly the same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>

#include "core/image.h"
#include "rig/rig_driver.h"

namespace btf {

/// Which camera takes the pictures, and its settings.
struct CameraSpec {
    std::string kind = "simulated";  ///< simulated | simulated-perspective | command
    // simulated (and simulated-perspective, which adds a camera model)
    std::string surface = "coins";
    std::string camera_model = "default";
    int size = 256, spp = 4;
    bool shadows = true;
    // command
    std::string command;
    std::string extension = "jpg";
    double timeout_s = 30;
    bool srgb = true;
};

/// How the rig is reached in rig mode.
struct RigConnectionSpec {
    /// Start the simulated grblHAL board(s) in-process instead of opening the rig's ports.
    bool simulate = false;
    double time_scale = 1;  ///< simulated boards run this many times faster (and so do waits)
    /// Controller addresses replacing the rig file's ("main" -> "/dev/pts/3" or "tcp:...").
    std::map<std::string, std::string> addresses;
    /// Faults injected into the simulated board (rig/grbl_simulator.h spec), for testing.
    std::string faults;
    /// The settings check, position trust, streaming mode and timing of this run (its
    /// `addresses` are ignored: the ones above count). Not stored: each run gives its own.
    RigDriverOptions link;
};

struct CaptureJob {
    /// render-only: no rig, every pair of the sampling rendered in parallel. Otherwise the
    /// steps of `schedule` (a file in DIR/inputs/) on the rig.
    bool render_only = true;
    std::string schedule;
    RigConnectionSpec rig;
    /// A sampling preset name, or the name of a file in DIR/inputs/ (sampling_is_file).
    std::string sampling = "tensortextures-777";
    bool sampling_is_file = false;
    uint64_t seed = 1;
    PixelFormat pixel_format = PixelFormat::Half;
    CameraSpec camera;
    int camera_attempts = 3;
    bool stop_on_camera_failure = false;
};

/// capture.yaml's text.
std::string format_capture_job(const CaptureJob& job);
/// Reads DIR/capture.yaml strictly (InputError "capture.yaml:line: key ...").
CaptureJob read_capture_job(const std::filesystem::path& dir);

/// "half" / "float"; parse_pixel_format throws InputError(where, ...) otherwise.
std::string pixel_format_name(PixelFormat format);
PixelFormat parse_pixel_format(const std::string& text, const std::string& where);

}  // namespace btf
