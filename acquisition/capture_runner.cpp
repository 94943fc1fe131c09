#include "acquisition/capture_runner.h"

#include <fmt/format.h>
#include <sys/statvfs.h>
#include <tbb/parallel_for_each.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>

#include "dataset/checksum.h"
#include "dataset/dataset_inspect.h"
#include "dataset/journal.h"
#include "core/atomic_file.h"
#include "core/progress.h"

namespace btf {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double seconds_since(Clock::time_point t0) {
    return std::chrono::duration<double>(Clock::now() - t0).count();
}

void default_log(const std::string& line) {
    std::fprintf(stderr, "%s\n", line.c_str());
}

/// Sleeps up to `seconds`, waking early when the run is told to stop (returns false then).
bool wait_unless_stopped(double seconds, const RunControl* control, bool abandon_only) {
    auto end = Clock::now() +
               std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    while (Clock::now() < end) {
        if (control && (control->abandon || (!abandon_only && control->stop))) return false;
        Clock::duration left = end - Clock::now();
        std::this_thread::sleep_for(std::min<Clock::duration>(left, std::chrono::milliseconds(20)));
    }
    return true;
}

/// Bytes one stored sample may take at most (uncompressed pixels plus header).
uint64_t sample_bytes_bound(const Dataset& d, PixelFormat format) {
    uint64_t per = format == PixelFormat::Half ? 2 : 4;
    uint64_t w = d.width > 0 ? uint64_t(d.width) : 4096,
             h = d.height > 0 ? uint64_t(d.height) : 4096;
    uint64_t c = d.channels > 0 ? uint64_t(d.channels) : 3;
    return w * h * c * per + 64 * 1024;
}

uint64_t free_bytes(const fs::path& dir) {
    struct statvfs s {};
    if (::statvfs(dir.c_str(), &s) != 0) return UINT64_MAX;  // unknown: let writes report it
    return uint64_t(s.f_bavail) * uint64_t(s.f_frsize);
}

/// Refuses to start (or go on) when the folder cannot take the next samples, before any
/// work is spent on them.
void check_disk(const Dataset& d, size_t samples, const CaptureOptions& o) {
    uint64_t need = sample_bytes_bound(d, o.pixel_format) * std::max<size_t>(samples, 1);
    uint64_t have = free_bytes(d.dir);
    if (have < need + o.keep_free_bytes)
        throw Error(fmt::format(
            "{}: not enough disk space: {:.1f} MiB free, {} more samples need up to {:.1f} MiB "
            "and {:.0f} MiB are kept free; free some space, then {}",
            d.dir.string(), double(have) / 1048576.0, samples, double(need) / 1048576.0,
            double(o.keep_free_bytes) / 1048576.0, resume_hint(d)));
}

/// A record as it reads back from the journal, so an uninterrupted run's manifest is built
/// from exactly what a resumed run would read.
JournalRecord canonical(const JournalRecord& r) {
    JournalRecord back;
    std::string why;
    if (!parse_journal_line(format_journal_line(r), &back, &why))
        throw Error("internal: journal record does not read back: " + why);
    return back;
}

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

/// The work of one sample shared by both modes: capture with retries, then store. Returns
/// false when the sample was abandoned on request.
class SampleWriter {
  public:
    SampleWriter(Dataset& d, Camera& camera, const CaptureOptions& o, CaptureReport& report)
        : d_(d), camera_(camera), o_(o), report_(report), journal_(d.dir) {
        log_ = o.log ? o.log : default_log;
    }

    /// Returns false if abandoned. Throws on a failure that stops the run.
    /// `defer`, if given, receives the storing (write, checksum, journal) to run elsewhere.
    bool capture_and_store(int step, int view, int light, const Direction& view_dir,
                           const Direction& light_dir,
                           const std::function<void(std::function<void()>)>& defer = {}) {
        CaptureRequest req;
        req.step = step;
        req.view = view;
        req.light = light;
        req.view_dir = view_dir;
        req.light_dir = light_dir;
        req.seed = d_.seed;
        req.sample_index = uint64_t(view) * d_.sampling.lights.size() + uint64_t(light);
        req.abandon = o_.control ? &o_.control->abandon : nullptr;

        JournalRecord rec;
        rec.view = view;
        rec.light = light;
        rec.view_achieved = view_dir;
        rec.light_achieved = light_dir;

        Image img;
        std::string failure;
        auto t0 = Clock::now();
        for (int attempt = 1; attempt <= o_.camera_attempts; ++attempt) {
            try {
                img = camera_.capture(req);
                check_size(img);
                failure.clear();
                break;
            } catch (const CaptureAbandoned&) {
                return false;
            } catch (const CameraError& e) {
                failure = e.what();
                log_(fmt::format("view {} light {}: camera failed (attempt {}/{}): {}", view, light,
                                 attempt, o_.camera_attempts, failure));
                if (attempt < o_.camera_attempts &&
                    !wait_unless_stopped(o_.camera_retry_wait_s, o_.control, true))
                    return false;
            }
        }
        add_time(report_.camera_s, t0);
        if (!failure.empty()) {
            rec.status = SampleStatus::Missing;
            rec.reason = fmt::format("camera failed {} times: {}", o_.camera_attempts, failure);
            record(rec);
            {
                std::lock_guard lock(mutex_);
                ++report_.missing;
            }
            if (o_.stop_on_camera_failure)
                throw Error(
                    fmt::format("view {} light {}: {}; the run stopped "
                                "(--stop-on-camera-failure); fix the camera, then {}",
                                view, light, rec.reason, resume_hint(d_)));
            return true;
        }
        rec.status = SampleStatus::Captured;
        rec.file = sample_file_name(view, light);
        if (defer)
            defer([this, rec, img = std::move(img)]() mutable { store(rec, img); });
        else
            store(rec, img);
        return true;
    }

    /// Writes a captured image and records it.
    void store(JournalRecord& rec, const Image& img) {
        auto t1 = Clock::now();
        DatasetEntry attrs_entry;
        {
            std::lock_guard lock(mutex_);
            attrs_entry = *d_.find(rec.view, rec.light);
        }
        attrs_entry.view_achieved = rec.view_achieved;
        attrs_entry.light_achieved = rec.light_achieved;
        check_disk(d_, 1, o_);
        write_image(d_.dir / rec.file, img, sample_attributes(d_, attrs_entry),
                    {o_.pixel_format, "zip"});
        rec.checksum = file_checksum(d_.dir / rec.file);
        record(rec);
        add_time(report_.write_s, t1);
        std::lock_guard lock(mutex_);
        ++report_.captured;
    }

    void write_manifest() {
        std::lock_guard lock(mutex_);
        write_dataset_manifest(d_);
        since_manifest_ = 0;
    }

  private:
    void check_size(const Image& img) {
        std::lock_guard lock(mutex_);
        if (d_.width == 0) {  // a camera whose image size is learnt from its first picture
            d_.width = img.width();
            d_.height = img.height();
            d_.channels = img.channels();
            return;
        }
        if (img.width() != d_.width || img.height() != d_.height || img.channels() != d_.channels)
            throw CameraError(fmt::format("image is {}x{}x{}, the dataset's are {}x{}x{}",
                                          img.width(), img.height(), img.channels(), d_.width,
                                          d_.height, d_.channels));
    }

    void record(const JournalRecord& rec) {
        JournalRecord c = canonical(rec);
        std::lock_guard lock(mutex_);
        journal_.append(c);  // fsynced: from here on the sample survives any crash
        apply_journal(d_, {c});
        if (++since_manifest_ >= o_.manifest_every) {
            write_dataset_manifest(d_);
            since_manifest_ = 0;
        }
    }

    void add_time(double& total, Clock::time_point t0) {
        double s = seconds_since(t0);
        std::lock_guard lock(mutex_);
        total += s;
    }

    Dataset& d_;
    Camera& camera_;
    const CaptureOptions& o_;
    CaptureReport& report_;
    JournalWriter journal_;
    std::function<void(const std::string&)> log_;
    std::mutex mutex_;
    int since_manifest_ = 0;
};

bool stop_requested(const CaptureOptions& o) {
    return o.control && (o.control->stop || o.control->abandon);
}

/// Moves to a step, recovering from rig faults by reconnecting and re-homing with back-off.
/// nullopt: stopped on request while waiting to reconnect.
std::optional<AxisPositions> move_with_recovery(
    CaptureRig& driver, const CaptureStep& s, const CaptureOptions& o, const Dataset& d,
    const std::function<void(const std::string&)>& log) {
    double backoff = o.rig_backoff_s;
    int reconnects = 0;
    for (;;) {
        try {
            return driver.move_to(s.axes);
        } catch (const RigFault& f) {
            log(fmt::format("rig: {} (moving to view {} light {})", f.what(), s.view, s.light));
            if (!f.reconnect_safe())
                throw Error(fmt::format("rig: {}; this needs a person at the rig; then {}",
                                        f.what(), resume_hint(d)));
            for (;;) {
                if (reconnects >= o.rig_recoveries)
                    throw Error(
                        fmt::format("rig: still failing after {} reconnects ({}); check "
                                    "the controller and cable, then {}",
                                    o.rig_recoveries, f.what(), resume_hint(d)));
                ++reconnects;
                log(
                    fmt::format("rig: paused; reconnecting in {:.1f} s (attempt {}/{}), then "
                                "homing again before any move",
                                backoff, reconnects, o.rig_recoveries));
                if (!wait_unless_stopped(backoff, o.control, false)) return std::nullopt;
                backoff = std::min(backoff * 2, 30.0);
                try {
                    driver.reconnect();
                    driver.home();
                    log("rig: reconnected and homed; continuing");
                    break;
                } catch (const RigFault& again) {
                    log(fmt::format("rig: reconnect failed: {}", again.what()));
                    if (!again.reconnect_safe())
                        throw Error(fmt::format("rig: {}; this needs a person at the rig; then {}",
                                                again.what(), resume_hint(d)));
                }
            }
        }
    }
}

}  // namespace

std::string resume_hint(const Dataset& d) {
    return fmt::format("resume with: btf capture --resume {}", d.dir.string());
}

Dataset open_capture_dataset(Dataset base, bool resume,
                             const std::function<void(const std::string&)>& log_in,
                             size_t* redone) {
    auto log = log_in ? log_in : default_log;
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
    auto log = o.log ? o.log : default_log;
    CaptureReport report;
    report.already = d.count(SampleStatus::Captured);
    auto t_start = Clock::now();
    SampleWriter writer(d, camera, o, report);

    if (!rig) {
        std::vector<std::pair<int, int>> pending;
        for (const auto& e : d.entries)
            if (e.status == SampleStatus::Missing) pending.push_back({e.view, e.light});
        check_disk(d, pending.size(), o);
        ProgressBar bar("render", pending.size(), o.quiet);
        std::atomic<bool> stopped{false};
        // Rendering keeps every core; files are written and fsynced on a thread of their own,
        // so the cores do not idle while the disk flushes.
        StoreQueue queue(8);
        std::thread storer([&] { queue.drain(); });
        auto defer = [&](std::function<void()> job) { queue.push(std::move(job)); };
        auto one = [&](const std::pair<int, int>& p) {
            if (stop_requested(o) || queue.failed()) {
                stopped = true;
                return;
            }
            const DatasetEntry& e = *d.find(p.first, p.second);
            int index = int(size_t(p.first) * d.sampling.lights.size() + size_t(p.second));
            if (!writer.capture_and_store(index, p.first, p.second, e.view_requested,
                                          e.light_requested, defer))
                stopped = true;
            bar.advance();
        };
        try {
            if (camera.concurrent())
                tbb::parallel_for_each(pending.begin(), pending.end(), one);
            else
                std::for_each(pending.begin(), pending.end(), one);
        } catch (...) {
            queue.close();
            storer.join();
            writer.write_manifest();
            throw;
        }
        queue.close();
        storer.join();
        if (queue.failed()) {
            writer.write_manifest();
            queue.rethrow();
        }
        report.stopped = stopped;
        if (report.stopped)
            bar.abandon();
        else
            bar.finish();
    } else {
        size_t todo = 0;
        double estimate = 0;
        for (const auto& s : steps) {
            const DatasetEntry* e = d.find(s.view, s.light);
            if (!e)
                throw InputError("schedule", fmt::format("step view {} light {} is not a pair of "
                                                         "the sampling",
                                                         s.view, s.light));
            if (e->status != SampleStatus::Captured) {
                ++todo;
                estimate += s.move_s + o.capture_estimate_s;
            }
        }
        check_disk(d, todo, o);
        ProgressBar progress("capture", todo, estimate, o.quiet);
        try {
            if (todo > 0) {
                auto t0 = Clock::now();
                rig->driver->home();
                report.move_s += seconds_since(t0);
            }
            for (size_t i = 0; i < steps.size(); ++i) {
                const CaptureStep& s = steps[i];
                if (d.find(s.view, s.light)->status == SampleStatus::Captured) continue;
                if (stop_requested(o)) {
                    report.stopped = true;
                    break;
                }
                auto t0 = Clock::now();
                std::optional<AxisPositions> reached =
                    move_with_recovery(*rig->driver, s, o, d, log);
                report.move_s += seconds_since(t0);
                if (!reached) {
                    report.stopped = true;
                    break;
                }
                auto [view_dir, light_dir] = rig->forward(*reached);
                auto t1 = Clock::now();
                if (!wait_unless_stopped(o.settle_wait_s, o.control, true)) {
                    report.stopped = true;
                    break;
                }
                rig->driver->trigger();
                wait_unless_stopped(o.exposure_wait_s, o.control, true);
                report.settle_s += seconds_since(t1);
                if (!writer.capture_and_store(int(i), s.view, s.light, view_dir, light_dir)) {
                    report.stopped = true;
                    break;
                }
                progress.advance(s.move_s + o.capture_estimate_s,
                                 fmt::format("v{:03d} l{:03d}", s.view, s.light));
            }
        } catch (...) {
            progress.abandon();
            writer.write_manifest();
            throw;
        }
        if (report.stopped)
            progress.abandon();
        else
            progress.finish();
    }
    writer.write_manifest();
    report.elapsed_s = seconds_since(t_start);
    return report;
}

}  // namespace btf
