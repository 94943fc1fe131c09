// What the end-to-end tests share: running the built `btf` program (its exit status and
// what it printed, stdout and stderr together; or in the background, its output in a log),
// a fresh folder per test case, a small sampling.
#pragma once

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace btf::test {

struct BtfRun {
    int status = -1;     ///< the exit status, -1 if the program did not exit normally
    std::string output;  ///< stdout and stderr together
};

/// The path of the built `btf` program.
inline std::string btf_program() {
    return BTF_BINARY_DIR "/bin/btf";
}

/// Runs a shell command line (its stderr joined to stdout).
inline BtfRun run_shell(const std::string& command_line) {
    const std::string command = command_line + " 2>&1";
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

/// Runs `btf ARGS` (ARGS as a shell would split them).
inline BtfRun run_btf(const std::string& args) {
    return run_shell(btf_program() + " " + args);
}

/// Starts `btf args...` (no shell) with stdout and stderr into `log`, appended to or
/// overwritten; returns its pid.
inline pid_t spawn_btf(const std::vector<std::string>& args, const std::filesystem::path& log,
                       bool append = true) {
    std::vector<std::string> all = {btf_program()};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork failed");
    if (pid == 0) {
        const int fd =
            ::open(log.c_str(), O_WRONLY | O_CREAT | (append ? O_APPEND : O_TRUNC), 0644);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        ::execv(all[0].c_str(), argv.data());
        ::_exit(127);
    }
    return pid;
}

/// Waits for the process; returns its exit status, or 128 + the signal that ended it.
inline int wait_for_exit(pid_t pid) {
    int status = 0;
    ::waitpid(pid, &status, 0);
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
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
