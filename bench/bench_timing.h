// Timing helpers shared by the benchmarks: wall and process-CPU clocks and medians. On a
// shared, loaded machine the ratio of CPU times is a steadier figure than that of wall times.
#pragma once

#include <time.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "core/clock.h"

namespace btf::bench {

using Clock = std::chrono::steady_clock;

using btf::seconds_since;

/// CPU seconds used by the whole process (all threads).
inline double cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace btf::bench
