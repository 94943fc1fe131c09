// Runs the built `btf` program from a test: its exit status and what it printed (stdout
// and stderr together).
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <stdexcept>
#include <string>

namespace btf::test {

struct BtfRun {
    int status = -1;     ///< the exit status, -1 if the program did not exit normally
    std::string output;  ///< stdout and stderr together
};

/// Runs `btf ARGS` (ARGS as a shell would split them).
inline BtfRun run_btf(const std::string& args) {
    const std::string command = std::string(BTF_BINARY_DIR "/bin/btf ") + args + " 2>&1";
    FILE* p = ::popen(command.c_str(), "r");
    if (!p) throw std::runtime_error("cannot run " + command);
    BtfRun r;
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
    const int status = ::pclose(p);
    r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    return r;
}

}  // namespace btf::test
