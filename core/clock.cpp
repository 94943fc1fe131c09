#include "core/clock.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace btf {

double seconds_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

std::string format_hms(double seconds) {
    // Beyond a million hours (and for NaN) lround would overflow: say so instead.
    constexpr double kMaxSeconds = 3600e6;
    if (!(seconds <= kMaxSeconds)) return "over 1000000:00:00";
    long s = std::lround(std::max(seconds, 0.0));
    return fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60);
}

}  // namespace btf
