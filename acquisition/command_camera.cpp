#include "acquisition/command_camera.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>

#include "core/srgb.h"

namespace btf {

namespace fs = std::filesystem;

std::string shell_quote(const std::string& s) {
    std::string out = "'";
    for (char c : s) {
        if (c == '\'')
            out += "'\\''";
        else
            out += c;
    }
    return out + "'";
}

namespace {

/// Substitutes {name} placeholders; `lookup` returns false for an unknown name.
template <class Lookup>
std::string substitute(const std::string& tmpl, Lookup lookup) {
    std::string out;
    for (size_t i = 0; i < tmpl.size(); ++i) {
        if (tmpl[i] != '{') {
            out += tmpl[i];
            continue;
        }
        size_t close = tmpl.find('}', i);
        if (close == std::string::npos) {
            out += tmpl.substr(i);
            break;
        }
        std::string value;
        if (!lookup(tmpl.substr(i + 1, close - i - 1), &value)) {
            out += tmpl.substr(i, close - i + 1);
        } else {
            out += value;
        }
        i = close;
    }
    return out;
}

/// The last non-empty line of a program's output, for the error message.
std::string last_line(const std::string& output) {
    size_t end = output.find_last_not_of("\n\r ");
    if (end == std::string::npos) return "";
    size_t start = output.rfind('\n', end);
    return output.substr(start == std::string::npos ? 0 : start + 1,
                         end + 1 - (start == std::string::npos ? 0 : start + 1));
}

/// A command started under /bin/sh in a process group of its own (so that a timeout kills
/// its children too), with its stdout and stderr on one pipe.
struct RunningCommand {
    pid_t pid = -1;
    int output_fd = -1;
};

RunningCommand start_shell(const std::string& command) {
    int pipe_fds[2];
    if (::pipe2(pipe_fds, O_CLOEXEC) != 0)
        throw Error(fmt::format("camera: cannot create a pipe: {}", std::strerror(errno)));
    const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
    pid_t pid = ::fork();
    if (pid < 0) {
        ::close(pipe_fds[0]);
        ::close(pipe_fds[1]);
        throw Error(fmt::format("camera: cannot start a process: {}", std::strerror(errno)));
    }
    if (pid == 0) {
        ::setpgid(0, 0);
        ::dup2(pipe_fds[1], 1);
        ::dup2(pipe_fds[1], 2);
        int devnull = ::open("/dev/null", O_RDONLY);
        if (devnull >= 0) ::dup2(devnull, 0);
        ::execv("/bin/sh", const_cast<char* const*>(argv));
        ::_exit(127);
    }
    ::setpgid(pid, pid);  // also here: no race with the child's own call
    ::close(pipe_fds[1]);
    ::fcntl(pipe_fds[0], F_SETFL, O_NONBLOCK);
    return {pid, pipe_fds[0]};
}

/// How a command ended, and the end of what it printed.
struct CommandOutcome {
    int status = 0;
    bool timed_out = false, abandoned = false;
    std::string output;
};

/// Collects the command's output until it exits, or kills its process group when it runs
/// past `timeout_s` or the run abandons the sample.
CommandOutcome wait_for(RunningCommand c, double timeout_s, const std::atomic<bool>* abandon) {
    using clock = std::chrono::steady_clock;
    auto deadline = clock::now() + std::chrono::duration<double>(timeout_s);
    CommandOutcome out;
    char buf[4096];
    for (;;) {
        pollfd p{c.output_fd, POLLIN, 0};
        ::poll(&p, 1, 20);
        for (ssize_t n; (n = ::read(c.output_fd, buf, sizeof buf)) > 0;) {
            out.output.append(buf, size_t(n));
            if (out.output.size() > 65536) out.output.erase(0, out.output.size() - 65536);
        }
        if (::waitpid(c.pid, &out.status, WNOHANG) == c.pid) break;
        out.abandoned = abandon && abandon->load();
        out.timed_out = clock::now() > deadline;
        if (out.timed_out || out.abandoned) {
            ::kill(-c.pid, SIGKILL);
            ::waitpid(c.pid, &out.status, 0);
            break;
        }
    }
    ::close(c.output_fd);
    return out;
}

/// Throws CameraError unless the command exited with status 0 and wrote `path`.
void check_outcome(const CommandOutcome& done, double timeout_s, const std::string& command,
                   const fs::path& path) {
    std::string tail = last_line(done.output);
    std::string said = tail.empty() ? "" : fmt::format(" (it said: {})", tail);
    std::error_code ec;
    if (done.timed_out) {
        fs::remove(path, ec);
        throw CameraError(
            fmt::format("camera command timed out after {} s{}: {}", timeout_s, said, command));
    }
    if (WIFSIGNALED(done.status))
        throw CameraError(fmt::format("camera command killed by signal {}{}: {}",
                                      WTERMSIG(done.status), said, command));
    if (WEXITSTATUS(done.status) != 0)
        throw CameraError(fmt::format("camera command failed with exit status {}{}: {}",
                                      WEXITSTATUS(done.status), said, command));
    if (!fs::is_regular_file(path, ec))
        throw CameraError(fmt::format("camera command wrote no file at {}{}", path.string(), said));
}

/// Reads the file the command wrote and removes it.
Image read_back(const fs::path& path) {
    std::error_code ec;
    Image img;
    try {
        img = read_image(path);
    } catch (const Error& e) {
        fs::remove(path, ec);
        throw CameraError(fmt::format("camera file unreadable: {}", e.what()));
    }
    fs::remove(path, ec);
    return img;
}

}  // namespace

CommandCamera::CommandCamera(CommandCameraOptions options) : options_(std::move(options)) {
    const std::string& t = options_.command_template;
    if (t.find("{path}") == std::string::npos)
        throw InputError("camera command", fmt::format("'{}' has no {{path}} placeholder", t));
    for (size_t i = t.find('{'); i != std::string::npos; i = t.find('{', i + 1)) {
        size_t close = t.find('}', i);
        std::string name = close == std::string::npos ? "" : t.substr(i + 1, close - i - 1);
        if (name != "path" && name != "view" && name != "light" && name != "step")
            throw InputError(
                "camera command",
                fmt::format("unknown placeholder '{}' (use {{path}} {{view}} "
                            "{{light}} {{step}})",
                            t.substr(i, close == std::string::npos ? 1 : close - i + 1)));
    }
    if (!(options_.timeout_s > 0))
        throw InputError("camera timeout", "must be a positive number of seconds");
}

std::string CommandCamera::description() const {
    return "command: " + options_.command_template;
}

std::string CommandCamera::command_for(const CaptureRequest& r, const fs::path& path) const {
    return substitute(options_.command_template, [&](const std::string& name, std::string* v) {
        if (name == "path")
            *v = shell_quote(path.string());
        else if (name == "view")
            *v = std::to_string(r.view);
        else if (name == "light")
            *v = std::to_string(r.light);
        else if (name == "step")
            *v = std::to_string(r.step);
        else
            return false;
        return true;
    });
}

Image CommandCamera::capture(const CaptureRequest& r) {
    fs::path path = options_.scratch_dir /
                    fmt::format(".capture-v{:03d}_l{:03d}.{}", r.view, r.light, options_.extension);
    std::error_code ec;
    fs::remove(path, ec);
    std::string command = command_for(r, path);
    CommandOutcome done = wait_for(start_shell(command), options_.timeout_s, r.abandon);
    if (done.abandoned) {
        fs::remove(path, ec);
        throw CaptureAbandoned();
    }
    check_outcome(done, options_.timeout_s, command, path);
    Image img = read_back(path);
    if (options_.srgb) srgb_decode(img);
    return img;
}

}  // namespace btf
