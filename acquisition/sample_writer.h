// SampleWriter: the work of one sample that both paths of the capture runner share (the
// render-only pass and the scheduled run): capture with retries, write the image atomically,
// checksum it, append the journal line (fsynced), fold it into the manifest, and record a
// sample that failed every attempt as missing. Plus the waits and disk checks of a run.
#pragma once

#include <chrono>
#include <cstddef>
#include <functional>
#include <mutex>
#include <string>

#include "acquisition/camera.h"
#include "acquisition/capture_runner.h"
#include "dataset/dataset.h"
#include "dataset/journal.h"

namespace btf {

using CaptureLog = std::function<void(const std::string&)>;

/// `log`, or one line on stderr when it is empty.
CaptureLog capture_log_or_stderr(const CaptureLog& log);

/// Sleeps up to `seconds`, waking early when the run is told to stop (returns false then);
/// with `abandon_only`, only an abandon wakes it.
bool wait_unless_stopped(double seconds, const RunControl* control, bool abandon_only);

/// What the file system of `dir` says about a failed write: " (the disk has no free inodes
/// left)", " (... read-only)", " (the disk is full: N KiB free)", or "" when nothing is wrong.
std::string disk_condition(const std::filesystem::path& dir);

/// Refuses to start (or go on) when the dataset folder cannot take the next `samples`
/// without eating into options.keep_free_bytes, before any work is spent on them.
void check_disk(const Dataset& dataset, size_t samples, const CaptureOptions& options);

class SampleWriter {
  public:
    /// Receives the recording of a captured sample (write, checksum, journal; or the journal
    /// line of a sample the camera failed) to run elsewhere, later, in the order it chooses.
    using Defer = std::function<void(std::function<void()>)>;

    /// Opens the dataset's journal for appending. Thread-safe from here on.
    SampleWriter(Dataset& dataset, Camera& camera, const CaptureOptions& options,
                 CaptureReport& report);

    /// Captures a pair (retrying the camera) and stores it, or records it as missing when
    /// every attempt failed. Returns false when the sample was abandoned on request (it is
    /// not recorded). Throws on a failure that stops the run.
    bool capture_and_store(int step, int view, int light, const Direction& view_dir,
                           const Direction& light_dir, const Defer& defer = {});

    /// Rewrites dataset.yaml from what has been recorded so far.
    void write_manifest();
    /// The same on the way out of a failed run: a failure is logged, never thrown in place of
    /// the error that stopped the run (the journal has every sample; the manifest is rebuilt
    /// from it on the next read).
    void write_manifest_after_failure() noexcept;

  private:
    CaptureRequest request(int step, int view, int light, const Direction& view_dir,
                           const Direction& light_dir) const;
    /// The image (and what the camera measured), or an empty one with *failure set after the
    /// last failed attempt; false when abandoned.
    bool capture_with_retries(const CaptureRequest& request, CameraShot& shot,
                              std::string& failure);
    void record_missing(JournalRecord& record, const std::string& failure);
    void store(JournalRecord& record, const Image& image);
    void check_size(const Image& image);
    void record(const JournalRecord& record);
    void add_time(double& total, std::chrono::steady_clock::time_point start);

    Dataset& d_;
    Camera& camera_;
    const CaptureOptions& o_;
    CaptureReport& report_;
    JournalWriter journal_;
    CaptureLog log_;
    std::mutex mutex_;
    int since_manifest_ = 0;
};

}  // namespace btf
