#include "core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/clock.h"

namespace btf {

ProgressBar::ProgressBar(std::string label, size_t total, bool quiet)
    : ProgressBar(std::move(label), total, 0.0, quiet) {
    weighted_ = false;
}

ProgressBar::ProgressBar(std::string label, size_t total, double estimated_total, bool quiet)
    : label_(std::move(label)),
      total_(total),
      weighted_(true),
      quiet_(quiet),
      tty_(::isatty(2) != 0),
      estimate_total_(estimated_total),
      start_(std::chrono::steady_clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() {
    finish();
}

void ProgressBar::advance(size_t n) {
    done_.fetch_add(n);
    if (quiet_) return;
    auto now = std::chrono::steady_clock::now();
    std::unique_lock lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock() || finished_) return;
    if (tty_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
    last_draw_ = now;
    draw(false);
}

void ProgressBar::advance(double estimate, std::string note) {
    std::lock_guard lock(mutex_);
    done_.fetch_add(1);
    estimate_done_ += estimate;
    note_ = std::move(note);
    auto now = std::chrono::steady_clock::now();
    if (quiet_ || finished_ || (tty_ && now - last_draw_ < std::chrono::milliseconds(100))) return;
    last_draw_ = now;
    draw(false);
}

void ProgressBar::finish() {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (!quiet_ && total_ > 0) draw(true);  // nothing to do, nothing to report
}

void ProgressBar::abandon() {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (line_open_) std::fprintf(stderr, "\n");
    line_open_ = false;
}

void ProgressBar::draw(bool final) {
    const size_t done = std::min(done_.load(), total_);
    const double frac = total_ ? double(done) / double(total_) : 1.0;
    const int decile = int(frac * 10);
    // Off a terminal: one line per tenth, and the complete state only as the final line.
    if (!tty_ && !final && (decile == last_decile_ || done == total_)) return;
    last_decile_ = decile;
    const double elapsed = seconds_since(start_);
    const double rate = elapsed > 0 ? double(done) / elapsed : 0;
    double left = -1;
    if (!final && done < total_) {
        if (!weighted_)
            left = rate > 0 ? double(total_ - done) / rate : -1;
        else if (estimate_done_ > 0)
            left = std::max(0.0, estimate_total_ - estimate_done_) * elapsed / estimate_done_;
    }
    constexpr int width = 30;
    const int filled = int(frac * width);
    const std::string bar =
        std::string(size_t(filled), '#') + std::string(size_t(width - filled), '.');
    std::string line =
        fmt::format("{} {}/{} [{}] {:3.0f}%  {:.1f}/s  elapsed {}", label_, done, total_, bar,
                    std::floor(frac * 100), rate, progress_duration(elapsed));
    if (left >= 0) line += "  eta " + progress_duration(left);
    if (!note_.empty() && !final) line += "  " + note_;
    if (tty_) {
        std::fprintf(stderr, "\r%s\033[K%s", line.c_str(), final ? "\n" : "");
        line_open_ = !final;
    } else {
        std::fprintf(stderr, "%s\n", line.c_str());
    }
    std::fflush(stderr);
}

std::string progress_duration(double seconds) {
    if (seconds < 59.95) return fmt::format("{:.1f}s", std::max(seconds, 0.0));
    const long s = std::lround(seconds);
    if (s < 3600) return fmt::format("{}m{:02d}s", s / 60, s % 60);
    return fmt::format("{}h{:02d}m", s / 3600, (s / 60) % 60);
}

}  // namespace btf
