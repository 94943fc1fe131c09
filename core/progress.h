// ProgressBar: the one progress reporter of every long job (render, capture, verify, export,
// fit, ...), on stderr, in one line format:
//   render 120/777 [####..........................]  15%  3.2/s  elapsed 37.5s  eta 3m25s
// redrawn in place on a terminal, one line per 10 % otherwise; the final line is printed
// once, by finish(). Silent when quiet.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <mutex>
#include <string>

namespace btf {

class ProgressBar {
  public:
    /// `total` items of equal cost: the ETA comes from the item rate.
    ProgressBar(std::string label, size_t total, bool quiet = false);
    /// Items of different, estimated cost (a schedule's move and capture times, in seconds):
    /// the ETA is the estimate left, scaled by how the run has kept to the estimates so far.
    ProgressBar(std::string label, size_t total, double estimated_total, bool quiet);
    ~ProgressBar();
    ProgressBar(const ProgressBar&) = delete;
    ProgressBar& operator=(const ProgressBar&) = delete;

    /// Thread-safe; redraws at most every 100 ms.
    void advance(size_t n = 1);
    /// One item of cost `estimate`, with a note shown at the end of the line ("v012 l003").
    void advance(double estimate, std::string note);
    /// Prints the final line once, unless there were no items (called by the destructor if
    /// not called).
    void finish();
    /// The job stopped early: ends a half-drawn terminal line; no final line follows.
    void abandon();
    size_t done() const { return done_.load(); }

  private:
    void draw(bool final);
    std::string label_;
    size_t total_;
    bool weighted_, quiet_, tty_, finished_ = false;
    double estimate_total_ = 0, estimate_done_ = 0;
    std::string note_;
    std::atomic<size_t> done_{0};
    std::chrono::steady_clock::time_point start_, last_draw_;
    int last_decile_ = -1;
    bool line_open_ = false;  ///< a terminal line drawn without its newline
    std::mutex mutex_;
};

/// A duration as the progress line shows it: "37.5s", "3m25s", "2h05m".
std::string progress_duration(double seconds);

}  // namespace btf
