// ProgressBar: progress on stderr for long jobs (rendering, capture, fitting), with rate
// and ETA; a redrawn line on a terminal, a line per 10 % otherwise; silent when quiet.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace btf {

class ProgressBar {
public:
    ProgressBar(std::string label, size_t total, bool quiet = false);
    ~ProgressBar();
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    /// Thread-safe; redraws at most every 100 ms.
    void advance(size_t n = 1);
    /// Prints the final line (called by the destructor if not called).
    void finish();
    size_t done() const { return done_.load(); }

private:
    void draw(bool final);
    std::string label_;
    size_t total_;
    bool quiet_, tty_, finished_ = false;
    std::atomic<size_t> done_{0};
    std::chrono::steady_clock::time_point start_, last_draw_;
    int last_decile_ = -1;
    std::mutex mutex_;
};

}  // namespace btf
