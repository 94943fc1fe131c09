#include "acquisition/capture_runner.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "acquisition/ordered_pipeline.h"
#include "acquisition/render_share.h"
#include "acquisition/sample_writer.h"
#include "core/atomic_file.h"
#include "core/clock.h"
#include "core/progress.h"
#include "dataset/dataset_inspect.h"
#include "dataset/journal.h"

namespace btf {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

bool stop_requested(const CaptureOptions& o) {
    return o.control && (o.control->stop || o.control->abandon);
}

// ---- render-only: every pending pair, in parallel ---------------------------------------

/// A bounded queue of storing jobs run by one thread; the first exception stops it and is
/// handed back to the caller.
class StoreQueue {
  public:
    explicit StoreQueue(size_t capacity) : capacity_(capacity) {}
    void push(std::function<void()> job) {
        std::unique_lock lock(mutex_);
        room_.wait(lock, [&] { return jobs_.size() < capacity_ || error_; });
        if (error_) return;  // the run is stopping; the sample is not recorded
        jobs_.push_back(std::move(job));
        ready_.notify_one();
    }
    void close() {
        std::lock_guard lock(mutex_);
        closed_ = true;
        ready_.notify_all();
    }
    void drain() {
        for (;;) {
            std::function<void()> job;
            {
                std::unique_lock lock(mutex_);
                ready_.wait(lock, [&] { return !jobs_.empty() || closed_; });
                if (jobs_.empty()) return;
                job = std::move(jobs_.front());
                jobs_.pop_front();
                room_.notify_one();
            }
            try {
                job();
            } catch (...) {
                std::lock_guard lock(mutex_);
                error_ = std::current_exception();
                jobs_.clear();
                room_.notify_all();
                return;
            }
        }
    }
    bool failed() {
        std::lock_guard lock(mutex_);
        return bool(error_);
    }
    void rethrow() { std::rethrow_exception(error_); }

  private:
    size_t capacity_;
    std::deque<std::function<void()>> jobs_;
    std::exception_ptr error_;
    bool closed_ = false;
    std::mutex mutex_;
    std::condition_variable ready_, room_;
};

/// The pairs not captured yet (none is excluded: those are never pending), in entry order.
std::vector<std::pair<int, int>> pending_pairs(const Dataset& d) {
    std::vector<std::pair<int, int>> pending;
    for (const auto& e : d.entries)
        if (e.status == SampleStatus::Missing) pending.push_back({e.view, e.light});
    return pending;
}

/// Captures the pairs, in parallel when the camera allows. Rendering keeps every core; the
/// samples are handed, in the order of `pending`, to a thread of their own that writes,
/// fsyncs and journals them, so the cores do not idle while the disk flushes and the journal
/// lists the samples in the same order however the renders interleave: an interrupted run
/// has journaled a prefix of that order, and its resume appends the rest, so the resumed
/// journal.log is byte-identical to an uninterrupted one. Returns true when stopped on request.
bool capture_in_parallel(const Dataset& d, const std::vector<std::pair<int, int>>& pending,
                         Camera& camera, SampleWriter& writer, const CaptureOptions& o) {
    ProgressBar bar("render", pending.size(), o.quiet);
    // Set by the recording stage, read by the stage that hands out the pairs.
    std::atomic<bool> stopped{false};
    StoreQueue queue(8);
    std::thread storer([&] { queue.drain(); });

    struct Sample {
        size_t index = 0;
        std::function<void()> record;  // writes and journals it (empty when abandoned)
        bool abandoned = false;
    };
    // A shared render: every rank learns the pending requests; the others' pictures arrive
    // in the recording stage, in order.
    std::vector<CaptureRequest> requests;
    for (size_t i = 0; i < pending.size(); ++i) {
        const auto& [view, light] = pending[i];
        const DatasetEntry& e = *d.find(view, light);
        requests.push_back(
            writer.request(int(size_t(view) * d.sampling.lights.size() + size_t(light)), view,
                           light, e.view_requested, e.light_requested));
    }
    RenderShare* share = o.share;
    if (share) share->begin(requests);
    auto here = [&](size_t i) { return !share || share->renders_here(i); };
    size_t next = 0;
    auto take = [&]() -> std::optional<Sample> {  // in order
        if (next == pending.size()) return std::nullopt;
        if (stopped || stop_requested(o) || queue.failed()) {
            stopped = true;
            return std::nullopt;
        }
        return Sample{next++, {}, false};
    };
    auto keep = [](Sample& s) {
        return [&s](std::function<void()> job) { s.record = std::move(job); };
    };
    auto shoot = [&](Sample s) {  // in parallel
        if (!here(s.index)) return s;
        const CaptureRequest& r = requests[s.index];
        s.abandoned =
            !writer.capture_and_store(r.step, r.view, r.light, r.view_dir, r.light_dir, keep(s));
        return s;
    };
    bool dropping = false;         // the recording stage's own: after an abandoned sample
    auto record = [&](Sample s) {  // in order
        // A stop request lets the samples in flight be recorded; after an abandoned one
        // nothing later is, so that the journal stays a prefix of the run's order.
        if (s.abandoned) {
            dropping = true;
            stopped = true;
        }
        if (dropping) return;
        if (!here(s.index)) {
            const CaptureRequest& r = requests[s.index];
            writer.store_rendered(r.view, r.light, r.view_dir, r.light_dir, share->receive(s.index),
                                  keep(s));
        }
        if (s.record) queue.push(std::move(s.record));
        bar.advance();
    };

    try {
        run_in_order<Sample>(camera.concurrent(), take, shoot, record);
    } catch (...) {
        queue.close();
        storer.join();
        writer.write_manifest_after_failure();
        throw;
    }
    queue.close();
    storer.join();
    if (queue.failed()) {
        writer.write_manifest_after_failure();
        queue.rethrow();
    }
    if (stopped)
        bar.abandon();
    else
        bar.finish();
    return stopped;
}

/// No rig: the camera (the simulator) takes each pending pair at its requested directions.
void run_render_only(Dataset& d, Camera& camera, SampleWriter& writer, const CaptureOptions& o,
                     CaptureReport& report) {
    std::vector<std::pair<int, int>> pending = pending_pairs(d);
    check_disk(d, pending.size(), o);
    report.stopped = capture_in_parallel(d, pending, camera, writer, o);
}

// ---- scheduled: the steps in order on the rig -------------------------------------------

// The one recovery policy for every exchange with the rig (the first homing, each move, each
// camera trigger, and the reconnects and homings of a recovery itself): what a RigFault
// allows is done by reconnecting and homing again with a doubling back-off, a rejected line
// at most once per step; anything else stops the run with the command that resumes it.

Error needs_a_person(const RigFault& fault, const Dataset& d, const std::string& why = "") {
    if (fault.kind() == ErrorKind::Input)
        return Error(fmt::format("rig: {}; then {}", fault.what(), resume_hint(d)),
                     ErrorKind::Input);
    return Error(fmt::format("rig: {}{}; this needs a person at the rig; then {}", fault.what(),
                             why, resume_hint(d)));
}

/// How far the recovery from rig faults has got within one step (or the first homing).
struct Recovery {
    int reconnects = 0;
    int rejections = 0;  ///< lines rejected (RigRecovery::RetryOnce)
    double backoff_s = 0;
};

/// Throws (the run stops) unless the policy lets the runner recover from `fault` itself.
void admit(const RigFault& fault, Recovery& r, const Dataset& d) {
    switch (fault.recovery()) {
        case RigRecovery::Stop:
            throw needs_a_person(fault, d);
        case RigRecovery::RetryOnce:
            if (r.rejections++ > 0) throw needs_a_person(fault, d, " (again after a reconnect)");
            return;
        case RigRecovery::Reconnect:
            return;
    }
}

/// Reconnects and homes again after `fault`, waiting a doubling back-off before each
/// attempt. Throws when the attempts run out or a fault needs a person; false: stopped on
/// request while waiting.
bool reconnect_and_home(CaptureRig& driver, const RigFault& fault, Recovery& r,
                        const CaptureOptions& o, const Dataset& d, const CaptureLog& log) {
    for (;;) {
        if (r.reconnects >= o.rig_recoveries)
            throw Error(
                fmt::format("rig: still failing after {} reconnects ({}); check the "
                            "controller and cable, then {}",
                            o.rig_recoveries, fault.what(), resume_hint(d)));
        ++r.reconnects;
        log(
            fmt::format("rig: paused; reconnecting in {:.1f} s (attempt {}/{}), then homing "
                        "again before any move",
                        r.backoff_s, r.reconnects, o.rig_recoveries));
        if (!wait_unless_stopped(r.backoff_s, o.control, false)) return false;
        r.backoff_s = std::min(r.backoff_s * 2, 30.0);
        try {
            driver.reconnect();
            driver.home();
            log("rig: reconnected and homed; continuing");
            return true;
        } catch (const RigFault& again) {
            log(fmt::format("rig: reconnect failed: {}", again.what()));
            if (o.control && o.control->abandon) return false;
            admit(again, r, d);
        }
    }
}

/// A fault of the exchange named by `context`: recovers by the policy (true: retry the
/// exchange), throws when the run must stop, false when it was stopped on request.
bool recover(CaptureRig& driver, const RigFault& fault, const std::string& context, Recovery& r,
             const CaptureOptions& o, const Dataset& d, const CaptureLog& log) {
    log(fmt::format("rig: {} ({})", fault.what(), context));
    // Ctrl-C twice or SIGTERM during an exchange: the rig was halted; a stop, not a fault.
    if (o.control && o.control->abandon) return false;
    admit(fault, r, d);
    return reconnect_and_home(driver, fault, r, o, d, log);
}

/// The first homing of a run, recovering from rig faults like a move does. False: stopped on
/// request.
bool home_with_recovery(CaptureRig& driver, const CaptureOptions& o, const Dataset& d,
                        const CaptureLog& log) {
    Recovery recovery{0, 0, o.rig_backoff_s};
    try {
        if (!driver.home_unless_trusted())
            log("rig: positions trusted (homed since power-up, or --trust-position): not "
                "homing again");
        return true;
    } catch (const RigFault& f) {
        return recover(driver, f, "homing before the first sample", recovery, o, d, log);
    }
}

/// Moves to a step, recovering from rig faults by the policy. nullopt: stopped on request.
std::optional<AxisPositions> move_with_recovery(CaptureRig& driver, const CaptureStep& s,
                                                Recovery& recovery, const CaptureOptions& o,
                                                const Dataset& d, const CaptureLog& log) {
    for (;;) {
        try {
            return driver.move_to(s.axes);
        } catch (const RigFault& f) {
            if (!recover(driver, f, fmt::format("moving to view {} light {}", s.view, s.light),
                         recovery, o, d, log))
                return std::nullopt;
        }
    }
}

/// The steps a run still has to capture, and the schedule's estimate of their time.
struct RemainingSteps {
    size_t count = 0;
    double estimate_s = 0;
};

RemainingSteps remaining_steps(const Dataset& d, const std::vector<CaptureStep>& steps,
                               const CaptureOptions& o) {
    RemainingSteps left;
    for (const auto& s : steps) {
        const DatasetEntry* e = d.find(s.view, s.light);
        if (!e)
            throw InputError("schedule", fmt::format("step view {} light {} is not a pair of "
                                                     "the sampling",
                                                     s.view, s.light));
        if (e->status != SampleStatus::Captured) {
            ++left.count;
            left.estimate_s += s.move_s + o.capture_estimate_s;
        }
    }
    return left;
}

/// One step: move there (recovering from rig faults), settle, trigger, capture and store at
/// the directions the rig reached. False: stopped on request.
bool capture_step(int index, const CaptureStep& s, RigConnection& rig, SampleWriter& writer,
                  const Dataset& d, const CaptureOptions& o, const CaptureLog& log,
                  CaptureReport& report) {
    for (Recovery recovery{0, 0, o.rig_backoff_s};;) {
        auto t0 = Clock::now();
        std::optional<AxisPositions> reached =
            move_with_recovery(*rig.driver, s, recovery, o, d, log);
        report.move_s += seconds_since(t0);
        if (!reached) return false;
        const ViewLight achieved = rig.forward(*reached);
        auto t1 = Clock::now();
        if (!wait_unless_stopped(o.settle_wait_s, o.control, true)) return false;
        try {
            rig.driver->trigger();
        } catch (const RigFault& f) {
            // The trigger line is lost with the link as a move is: recover, go there again.
            if (!recover(*rig.driver, f, fmt::format("view {} light {}", s.view, s.light), recovery,
                         o, d, log))
                return false;
            continue;
        }
        wait_unless_stopped(o.exposure_wait_s, o.control, true);
        report.settle_s += seconds_since(t1);
        return writer.capture_and_store(index, s.view, s.light, achieved.view, achieved.light);
    }
}

/// Homes once, then takes the steps not captured yet in schedule order.
void capture_steps(const Dataset& d, const std::vector<CaptureStep>& steps, RigConnection& rig,
                   SampleWriter& writer, const CaptureOptions& o, ProgressBar& progress,
                   bool any_left, CaptureReport& report) {
    const CaptureLog log = capture_log_or_stderr(o.log);
    if (any_left) {
        auto t0 = Clock::now();
        bool homed = home_with_recovery(*rig.driver, o, d, log);
        report.move_s += seconds_since(t0);
        if (!homed) {
            report.stopped = true;
            return;
        }
    }
    for (size_t i = 0; i < steps.size(); ++i) {
        const CaptureStep& s = steps[i];
        if (d.find(s.view, s.light)->status == SampleStatus::Captured) continue;
        if (stop_requested(o) || !capture_step(int(i), s, rig, writer, d, o, log, report)) {
            report.stopped = true;
            return;
        }
        progress.advance(s.move_s + o.capture_estimate_s,
                         fmt::format("v{:03d} l{:03d}", s.view, s.light));
    }
}

/// With a rig: the schedule's steps in order, each at the directions the rig reached.
void run_scheduled(Dataset& d, const std::vector<CaptureStep>& steps, RigConnection& rig,
                   SampleWriter& writer, const CaptureOptions& o, CaptureReport& report) {
    RemainingSteps left = remaining_steps(d, steps, o);
    check_disk(d, left.count, o);
    const CaptureLog log = capture_log_or_stderr(o.log);
    RunControl* control = o.control;
    rig.driver->supervise([control] { return control && control->abandon.load(); }, log,
                          control ? control->operator_continue : std::function<bool()>());
    ProgressBar progress("capture", left.count, left.estimate_s, o.quiet);
    try {
        capture_steps(d, steps, rig, writer, o, progress, left.count > 0, report);
    } catch (...) {
        progress.abandon();
        writer.write_manifest_after_failure();
        throw;
    }
    if (report.stopped)
        progress.abandon();
    else
        progress.finish();
}

}  // namespace

std::string resume_hint(const Dataset& d) {
    return resume_hint(d.dir);
}

std::string resume_hint(const fs::path& dir) {
    return fmt::format("resume with: btf capture --resume {}", dir.string());
}

void require_writable_capture(const fs::path& dir) {
    try {
        write_file_atomically(dir / ".write-test", "ok\n");
    } catch (const Error& e) {
        throw Error(fmt::format("{}: the dataset folder cannot be written{} ({}); make it "
                                "writable, then {}",
                                dir.string(), disk_condition(dir), e.what(), resume_hint(dir)),
                    e.kind());
    }
    std::error_code ec;
    fs::remove(dir / ".write-test", ec);
}

Dataset open_capture_dataset(Dataset base, bool resume, const CaptureLog& log_in, size_t* redone) {
    const CaptureLog log = capture_log_or_stderr(log_in);
    const fs::path dir = base.dir;
    std::error_code ec;
    if (!resume) {
        if (fs::exists(dir / "dataset.yaml", ec) || fs::exists(dir / "journal.log", ec))
            throw InputError(dir.string(),
                             "already holds a capture; use --resume to continue it "
                             "or choose a new folder");
        fs::create_directories(dir / "images", ec);
        if (ec) throw InputError(dir.string(), "cannot create the dataset folder: " + ec.message());
    } else if (!fs::exists(dir / "dataset.yaml", ec) && !fs::exists(dir / "capture.yaml", ec)) {
        // (capture.yaml without a manifest: a run killed before its first manifest write)
        throw InputError(dir.string(), "no capture to resume here (no dataset.yaml)");
    }
    // Unwritable folders are found now, not after the first (possibly hour-long) sample.
    if (resume)
        require_writable_capture(dir);
    else
        write_file_atomically(dir / ".write-test", "ok\n");
    fs::remove(dir / ".write-test", ec);
    fs::create_directories(dir / "images", ec);

    Dataset d = std::move(base);
    if (resume) {
        apply_journal(d, read_journal(dir));
        VerifyOptions vo;
        vo.quiet = true;
        VerifyReport v = verify_dataset(d, vo);
        for (const auto& p : v.problems) log("resume: " + p + "; capturing it again");
        for (const auto& [view, light] : v.bad_pairs) {
            DatasetEntry& e = *d.find(view, light);
            e.status = SampleStatus::Missing;
            e.file.clear();
            e.checksum.clear();
            e.reason = "damaged file found at resume";
        }
        if (redone) *redone = v.bad_pairs.size();
        // Temporary files of a sample that was being written when the run died.
        for (const auto& f : v.stray_files)
            if (fs::path(f).filename().string().starts_with(".")) fs::remove(dir / f, ec);
    }
    write_dataset_manifest(d);
    return d;
}

CaptureReport run_capture(Dataset& d, const std::vector<CaptureStep>& steps, Camera& camera,
                          RigConnection* rig, const CaptureOptions& o) {
    CaptureReport report;
    report.already = d.count(SampleStatus::Captured);
    auto t_start = Clock::now();
    try {
        SampleWriter writer(d, camera, o, report);
        if (rig)
            run_scheduled(d, steps, *rig, writer, o, report);
        else
            run_render_only(d, camera, writer, o, report);
        writer.write_manifest();
    } catch (const Error& e) {
        // Whatever stopped the run (a journal or manifest write, a disk, a rig), the folder
        // is consistent: say how to go on.
        std::string message = e.what();
        if (message.find(resume_hint(d)) != std::string::npos) throw;
        throw Error(fmt::format("{}; fix that, then {}", message, resume_hint(d)), e.kind());
    } catch (const fs::filesystem_error& e) {
        throw Error(fmt::format("{}: {}; fix that, then {}", e.path1().string(), e.code().message(),
                                resume_hint(d)));
    }
    report.elapsed_s = seconds_since(t_start);
    return report;
}

}  // namespace btf
