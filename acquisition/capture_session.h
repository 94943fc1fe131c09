// A `btf capture` session: sets up a dataset folder from a CaptureJob (camera, sampling, rig),
// or picks up the one stored in a folder for --resume, and runs the capture runner on it.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include "acquisition/capture_job.h"
#include "acquisition/capture_runner.h"

namespace btf {

struct SessionOptions {
    bool quiet = false;
    RunControl* control = nullptr;
    std::function<void(const std::string&)> log;  ///< default: stderr
};

/// Starts a new capture into `dir` (which must not hold one): copies `sampling_source` (a
/// preset name or a ring-list YAML file) into DIR/inputs/, writes DIR/capture.yaml, then runs.
CaptureReport start_capture(CaptureJob job, const std::string& sampling_source,
                            const std::filesystem::path& dir, const SessionOptions& options);

/// Continues the capture stored in `dir`: verifies what is there and captures the rest.
CaptureReport resume_capture(const std::filesystem::path& dir, const SessionOptions& options);

}  // namespace btf
