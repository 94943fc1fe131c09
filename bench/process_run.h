// Whole-process measurements for the benchmarks: a shell command run under /usr/bin/time,
// giving its wall seconds and peak RSS, with chosen lines of its output echoed.
#pragma once

#include <cstdio>
#include <cstring>
#include <string>

namespace btf::bench {

struct ProcessRun {
    double seconds = 0, peak_mb = 0;
    bool ok = false;
};

/// Runs `command` (stdout and stderr together); the lines starting with `keep` are echoed,
/// indented. Under mpirun the peak RSS is mpirun's own, not its ranks'.
inline ProcessRun run_process(const std::string& command, const char* keep = nullptr) {
    const std::string cmd = "/usr/bin/time -f 'TIME %e %M' " + command + " 2>&1";
    ProcessRun r;
    if (FILE* p = ::popen(cmd.c_str(), "r")) {
        char line[4096];
        while (std::fgets(line, sizeof line, p)) {
            double s, kb;
            if (std::sscanf(line, "TIME %lf %lf", &s, &kb) == 2) {
                r.seconds = s;
                r.peak_mb = kb / 1024.0;
            } else if (keep && std::strncmp(line, keep, std::strlen(keep)) == 0) {
                std::printf("    %s", line);
            }
        }
        r.ok = ::pclose(p) == 0;
    }
    return r;
}

}  // namespace btf::bench
