#include "core/progress.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "core/clock.h"

namespace btf {

ProgressBar::ProgressBar(std::string label, size_t total, bool quiet)
    : label_(std::move(label)), total_(total), quiet_(quiet), tty_(::isatty(2) != 0),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressBar::~ProgressBar() { finish(); }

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

void ProgressBar::finish() {
    std::lock_guard lock(mutex_);
    if (finished_) return;
    finished_ = true;
    if (!quiet_) draw(true);
}

void ProgressBar::draw(bool final) {
    size_t done = std::min(done_.load(), total_);
    double elapsed = seconds_since(start_);
    double frac = total_ ? double(done) / double(total_) : 1.0;
    int decile = int(frac * 10);
    if (!tty_ && !final && decile == last_decile_) return;
    last_decile_ = decile;
    double rate = elapsed > 0 ? double(done) / elapsed : 0;
    std::string eta = (rate > 0 && done < total_)
                          ? fmt::format(" ETA {:.0f}s", double(total_ - done) / rate)
                          : std::string();
    constexpr int width = 30;
    int filled = int(frac * width);
    std::string bar = std::string(size_t(filled), '#') + std::string(size_t(width - filled), '.');
    std::string line = fmt::format("{} [{}] {}/{} {:.1f}/s {:.1f}s{}", label_, bar, done, total_,
                                   rate, elapsed, eta);
    if (tty_)
        std::fprintf(stderr, "\r%s\033[K%s", line.c_str(), final ? "\n" : "");
    else
        std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
}

}  // namespace btf
