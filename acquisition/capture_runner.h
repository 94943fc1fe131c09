// The capture runner: executes a schedule's steps on a rig with a camera into a dataset
// folder (move, wait, settle, trigger, capture, write the image, journal it), resuming from
// the journal, retrying the camera, recovering the rig, and stopping cleanly on request.
// Render-only mode skips the rig and captures every pending pair in parallel.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "acquisition/camera.h"
#include "acquisition/capture_rig.h"
#include "dataset/dataset.h"

namespace btf {

class RenderShare;

/// One step of a schedule as the runner sees it.
struct CaptureStep {
    int view = 0, light = 0;
    AxisPositions axes;  ///< rig mode: every axis target
    double move_s = 0;   ///< the schedule's estimate of the move into this step
};

/// Set from another thread (a signal handler's watcher): `stop` finishes the current sample
/// and stops; `abandon` gives the current sample up at once (it is not recorded).
struct RunControl {
    std::atomic<bool> stop{false}, abandon{false};
    /// Polled while the machine holds by itself: true when the operator asks to continue
    /// (the CLI: Enter on its terminal). Not for signal handlers.
    std::function<bool()> operator_continue;
};

/// The rig side of a capture: the driver and the forward kinematics that turn the reported
/// positions into the directions the camera and light actually have.
struct RigConnection {
    CaptureRig* driver = nullptr;
    std::function<ViewLight(const AxisPositions&)> forward;
};

struct CaptureOptions {
    int camera_attempts = 3;  ///< tries per sample before it is marked missing
    double camera_retry_wait_s = 0.5;
    bool stop_on_camera_failure = false;  ///< stop the run instead of marking it missing
    int rig_recoveries = 4;               ///< reconnect + re-home attempts per fault
    double rig_backoff_s = 1;             ///< first back-off, doubled each time (at most 30 s)
    double settle_wait_s = 0;             ///< waited after each move (settle_s / time scale)
    double exposure_wait_s = 0;           ///< waited after the trigger (exposure_s / time scale)
    double capture_estimate_s = 0;        ///< the schedule's settle + exposure, for the ETA
    PixelFormat pixel_format = PixelFormat::Half;
    int manifest_every = 25;  ///< rewrite dataset.yaml after this many samples
    /// Disk space to leave free: the run refuses to start, or stops before a sample, when
    /// the next samples would eat into it.
    uint64_t keep_free_bytes = 64ull << 20;
    bool quiet = false;
    /// One line per problem (camera retries, rig faults); default: stderr.
    std::function<void(const std::string&)> log;
    RunControl* control = nullptr;
    /// Render-only: the pairs are shared with other processes (acquisition/render_share.h);
    /// this one still writes and journals them all.
    RenderShare* share = nullptr;
};

/// What a run did, and where its time went (for the benchmark).
struct CaptureReport {
    size_t already = 0;                ///< captured before this run (verified)
    size_t redone = 0;                 ///< found damaged at resume and captured again
    size_t captured = 0, missing = 0;  ///< by this run
    bool stopped = false;              ///< stopped on request before the end
    double elapsed_s = 0, move_s = 0, settle_s = 0, camera_s = 0, write_s = 0;
};

/// Prepares the dataset folder for a run. `base` is the manifest as the schedule defines it
/// (make_dataset + excluded pairs). A fresh folder gets the manifest and images/; with
/// `resume`, the journal is applied, every captured file is checked against its checksum,
/// and damaged ones are set to missing so they are captured again (counted in *redone).
/// Refuses (InputError) a fresh run into a folder that already holds a dataset, a resume of
/// one that does not, and an unwritable folder.
Dataset open_capture_dataset(Dataset base, bool resume,
                             const std::function<void(const std::string&)>& log,
                             size_t* redone = nullptr);

/// Before a resume writes anything: throws (with the resume command) when the folder of a
/// capture cannot be written (read-only, full, no inodes left).
void require_writable_capture(const std::filesystem::path& dir);

/// Runs the steps in order (rig != nullptr) or every pending pair in parallel (render-only;
/// the camera must be concurrent()). Samples already captured are skipped. Throws btf::Error
/// for what stops a run (rig lost, camera failure with stop_on_camera_failure, disk full):
/// everything finished before it is in the journal and the manifest.
CaptureReport run_capture(Dataset& dataset, const std::vector<CaptureStep>& steps, Camera& camera,
                          RigConnection* rig, const CaptureOptions& options);

/// The words printed when a run stops early: how to continue.
std::string resume_hint(const Dataset& dataset);
std::string resume_hint(const std::filesystem::path& dir);

}  // namespace btf
