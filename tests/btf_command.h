// What the end-to-end tests share: running the built `btf` program (its exit status and
// what it printed, stdout and stderr together), a fresh folder per test case, a small
// sampling.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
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

/// A ring-list sampling of 9 views x 5 lights (one pair below the rig's minimum separation),
/// small enough to plan in a moment.
inline constexpr const char* kSmallSampling =
    "name: small\n"
    "views: [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 4}, {theta_deg: 60, count: 4}]\n"
    "lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 4}]\n";

/// A fresh, empty folder for one test case under the build tree (ctest runs them in
/// parallel, so each case names its own).
inline std::filesystem::path scratch_dir(const std::string& name) {
    const std::filesystem::path dir =
        std::filesystem::path(BTF_BINARY_DIR) / "cli_test_scratch" / name;
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    return dir;
}

}  // namespace btf::test
