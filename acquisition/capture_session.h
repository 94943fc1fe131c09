// A `btf capture` session: sets up a dataset folder from a CaptureJob (camera, sampling, rig),
// or picks up the one stored in a folder for --resume, and runs the capture runner on it.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "acquisition/capture_job.h"
#include "acquisition/capture_runner.h"

namespace btf {

struct SessionOptions {
    bool quiet = false;
    RunControl* control = nullptr;
    std::function<void(const std::string&)> log;  ///< default: stderr
    /// A render-only capture shared with other processes (acquisition/render_share.h).
    RenderShare* share = nullptr;
};

/// The camera of the capture stored in `dir` (its capture.yaml), as a run of it uses, and
/// how often it is tried per sample: what the other processes of a shared render take their
/// pictures with.
struct CaptureCamera {
    std::unique_ptr<Camera> camera;
    int attempts = 1;
};
CaptureCamera camera_of_capture(const std::filesystem::path& dir);

/// Starts a new capture into `dir` (which must not hold one). `source` is the sampling (a
/// preset name or ring-list YAML file) for a render-only job, the schedule.yaml otherwise;
/// files are copied into DIR/inputs/. Writes DIR/capture.yaml, then runs. Every input is
/// checked before anything is written.
CaptureReport start_capture(CaptureJob job, const std::string& source,
                            const std::filesystem::path& dir, const SessionOptions& options);

/// What a resumed run may change: new controller addresses (after a power cut USB ports are
/// often renumbered; recorded in capture.yaml for later resumes) and this run's link options.
struct ResumeChanges {
    std::map<std::string, std::string> addresses;
    RigDriverOptions link;
};

/// What `btf dataset verify` checks of a capture's own inputs: the schedule it ran
/// (DIR/capture.yaml names it), every step against its pair through the forward kinematics
/// (rig/schedule_check.h). One line per problem, naming the file; none for a folder that is
/// not a capture (an import) or a render-only one. Throws InputError for an unreadable
/// capture.yaml or schedule.
std::vector<std::string> capture_input_problems(const std::filesystem::path& dir);

/// Continues the capture stored in `dir`: verifies what is there and captures the rest.
CaptureReport resume_capture(const std::filesystem::path& dir, const SessionOptions& options,
                             const ResumeChanges& changes = {});

}  // namespace btf
