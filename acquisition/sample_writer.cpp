#include "acquisition/sample_writer.h"

#include <fmt/format.h>
#include <sys/statvfs.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <thread>

#include "core/clock.h"
#include "dataset/checksum.h"

namespace btf {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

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

/// A record as it reads back from the journal, so an uninterrupted run's manifest is built
/// from exactly what a resumed run would read.
JournalRecord canonical(const JournalRecord& r) {
    JournalRecord back;
    std::string why;
    if (!parse_journal_line(format_journal_line(r), &back, &why))
        throw Error("internal: journal record does not read back: " + why);
    return back;
}

}  // namespace

std::string disk_condition(const fs::path& dir) {
    struct statvfs s {};
    if (::statvfs(dir.c_str(), &s) != 0) return "";
    if (s.f_flag & ST_RDONLY) return " (the dataset folder's file system is read-only)";
    if (s.f_files > 0 && s.f_favail == 0) return " (the disk has no free inodes left)";
    if (uint64_t(s.f_bavail) * uint64_t(s.f_frsize) < (1u << 20))
        return fmt::format(" (the disk is full: {} KiB free)",
                           uint64_t(s.f_bavail) * uint64_t(s.f_frsize) / 1024);
    return "";
}

CaptureLog capture_log_or_stderr(const CaptureLog& log) {
    if (log) return log;
    return [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
}

bool wait_unless_stopped(double seconds, const RunControl* control, bool abandon_only) {
    // Saturated: an absurd wait must not overflow the clock's ticks (undefined behaviour).
    seconds = std::isnan(seconds) ? 0.0 : std::clamp(seconds, 0.0, 1e7);
    auto end = Clock::now() +
               std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(seconds));
    while (Clock::now() < end) {
        if (control && (control->abandon || (!abandon_only && control->stop))) return false;
        Clock::duration left = end - Clock::now();
        std::this_thread::sleep_for(std::min<Clock::duration>(left, std::chrono::milliseconds(20)));
    }
    return true;
}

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

SampleWriter::SampleWriter(Dataset& d, Camera& camera, const CaptureOptions& o,
                           CaptureReport& report)
    : d_(d),
      camera_(camera),
      o_(o),
      report_(report),
      journal_(d.dir),
      log_(capture_log_or_stderr(o.log)) {}

bool SampleWriter::capture_and_store(int step, int view, int light, const Direction& view_dir,
                                     const Direction& light_dir, const Defer& defer) {
    RenderedSample sample;
    auto t0 = Clock::now();
    if (!capture_with_retries(camera_, request(step, view, light, view_dir, light_dir), o_, log_,
                              sample, [this](const Image& img) { check_size(img); }))
        return false;
    add_time(report_.camera_s, t0);
    store_rendered(view, light, view_dir, light_dir, std::move(sample), defer);
    return true;
}

void SampleWriter::store_rendered(int view, int light, const Direction& view_dir,
                                  const Direction& light_dir, RenderedSample sample,
                                  const Defer& defer) {
    JournalRecord rec;
    rec.view = view;
    rec.light = light;
    // What the camera measured (the plate's pose) beats what the rig says it reached.
    const bool measured = sample.failure.empty() && sample.measured;
    rec.view_achieved = measured ? sample.measured->view : view_dir;
    rec.light_achieved = measured ? sample.measured->light : light_dir;
    if (sample.failure.empty() && !sample.image.empty()) {
        try {
            check_size(sample.image);  // a no-op for a picture taken here (checked already)
        } catch (const CameraError& e) {
            sample.failure = e.what();
            sample.image = Image();
        }
    }
    if (!sample.failure.empty() || sample.image.empty()) {
        std::string failure = sample.failure.empty() ? "no image" : sample.failure;
        if (defer)
            defer([this, rec, failure]() mutable { record_missing(rec, failure); });
        else
            record_missing(rec, failure);
        return;
    }
    rec.status = SampleStatus::Captured;
    rec.file = sample_file_name(view, light);
    if (defer)
        defer([this, rec, img = std::move(sample.image)]() mutable { store(rec, img); });
    else
        store(rec, sample.image);
}

void SampleWriter::write_manifest() {
    std::lock_guard lock(mutex_);
    write_dataset_manifest(d_);
    since_manifest_ = 0;
}

void SampleWriter::write_manifest_after_failure() noexcept {
    try {
        write_manifest();
    } catch (const std::exception& e) {
        // Never in place of the error that stopped the run: the journal has every sample,
        // and the manifest is rebuilt from it when the dataset is next opened.
        try {
            log_(
                fmt::format("dataset.yaml not updated ({}); journal.log has every sample and "
                            "the manifest is rebuilt from it when the dataset is next read",
                            e.what()));
        } catch (...) {
        }
    }
}

CaptureRequest SampleWriter::request(int step, int view, int light, const Direction& view_dir,
                                     const Direction& light_dir) const {
    CaptureRequest req;
    req.step = step;
    req.view = view;
    req.light = light;
    req.view_dir = view_dir;
    req.light_dir = light_dir;
    req.seed = d_.seed;
    req.sample_index = uint64_t(view) * d_.sampling.lights.size() + uint64_t(light);
    req.abandon = o_.control ? &o_.control->abandon : nullptr;
    return req;
}

bool capture_with_retries(Camera& camera, const CaptureRequest& req, const CaptureOptions& o,
                          const CaptureLog& log, RenderedSample& sample,
                          const std::function<void(const Image&)>& check) {
    for (int attempt = 1; attempt <= o.camera_attempts; ++attempt) {
        try {
            CameraShot shot = camera.capture_measured(req);
            sample.image = std::move(shot.image);
            sample.measured = shot.measured;
            if (check) check(sample.image);
            sample.failure.clear();
            break;
        } catch (const CaptureAbandoned&) {
            return false;
        } catch (const CameraError& e) {
            sample.image = Image();
            sample.measured.reset();
            sample.failure = e.what();
            log(fmt::format("view {} light {}: camera failed (attempt {}/{}): {}", req.view,
                            req.light, attempt, o.camera_attempts, sample.failure));
            if (attempt < o.camera_attempts &&
                !wait_unless_stopped(o.camera_retry_wait_s, o.control, true))
                return false;
        }
    }
    return true;
}

void SampleWriter::record_missing(JournalRecord& rec, const std::string& failure) {
    rec.status = SampleStatus::Missing;
    rec.reason = fmt::format("camera failed {} times: {}", o_.camera_attempts, failure);
    record(rec);
    {
        std::lock_guard lock(mutex_);
        ++report_.missing;
    }
    if (o_.stop_on_camera_failure)
        throw Error(
            fmt::format("view {} light {}: {}; the run stops on a camera failure "
                        "(stop_on_camera_failure); fix the camera, then {}",
                        rec.view, rec.light, rec.reason, resume_hint(d_)));
}

void SampleWriter::store(JournalRecord& rec, const Image& img) {
    auto t1 = Clock::now();
    DatasetEntry attrs_entry;
    {
        std::lock_guard lock(mutex_);
        attrs_entry = *d_.find(rec.view, rec.light);
    }
    attrs_entry.view_achieved = rec.view_achieved;
    attrs_entry.light_achieved = rec.light_achieved;
    check_disk(d_, 1, o_);
    try {
        write_image(d_.dir / rec.file, img, sample_attributes(d_, attrs_entry),
                    {o_.pixel_format, "zip"});
    } catch (const Error& e) {
        // The first cause of the stop, said as itself (and what the disk says about it).
        throw Error(fmt::format("view {} light {}: the image could not be written: {}{}; {}",
                                rec.view, rec.light, e.what(), disk_condition(d_.dir),
                                resume_hint(d_)));
    }
    rec.checksum = file_checksum(d_.dir / rec.file);
    record(rec);
    add_time(report_.write_s, t1);
    std::lock_guard lock(mutex_);
    ++report_.captured;
}

void SampleWriter::check_size(const Image& img) {
    std::lock_guard lock(mutex_);
    if (d_.width == 0) {  // a camera whose image size is learnt from its first picture
        d_.width = img.width();
        d_.height = img.height();
        d_.channels = img.channels();
        return;
    }
    if (img.width() != d_.width || img.height() != d_.height || img.channels() != d_.channels)
        throw CameraError(fmt::format("image is {}x{}x{}, the dataset's are {}x{}x{}", img.width(),
                                      img.height(), img.channels(), d_.width, d_.height,
                                      d_.channels));
}

void SampleWriter::record(const JournalRecord& rec) {
    JournalRecord c = canonical(rec);
    std::lock_guard lock(mutex_);
    journal_.append(c);  // fsynced: from here on the sample survives any crash
    apply_journal(d_, {c});
    if (++since_manifest_ >= o_.manifest_every) {
        write_dataset_manifest(d_);
        since_manifest_ = 0;
    }
}

void SampleWriter::add_time(double& total, Clock::time_point t0) {
    double s = seconds_since(t0);
    std::lock_guard lock(mutex_);
    total += s;
}

}  // namespace btf
