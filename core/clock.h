// Elapsed time: measuring it on the steady clock and printing it as hours:minutes:seconds,
// for progress lines, schedule estimates, reports and benchmarks.
#pragma once

#include <chrono>
#include <string>

namespace btf {

/// Seconds on the steady clock from `start` until now.
double seconds_since(std::chrono::steady_clock::time_point start);

/// Hours:minutes:seconds, rounded to the nearest second, "1:02:03"; negative durations
/// print as "0:00:00", more than a million hours (or NaN) as "over 1000000:00:00".
std::string format_hms(double seconds);

}  // namespace btf
