#include "rig/rig_console.h"

#include <fmt/format.h>
#include <poll.h>
#include <unistd.h>

#include <fstream>
#include <vector>

#include "rig/grbl_codes.h"

namespace btf {

std::string explain_controller_line(const std::string& line) {
    if (auto e = parse_error(line)) return fmt::format("{} ({})", line, grbl_error_text(*e));
    if (auto a = parse_alarm(line)) return fmt::format("{} ({})", line, grbl_alarm_text(*a));
    return line;
}

namespace {

/// The real-time command a console line stands for, or 0.
char realtime_key(const std::string& line) {
    if (line == "?") return '?';
    if (line == "!") return '!';
    if (line == "~") return '~';
    if (line == "^X" || line == "^x" || line == "ctrl-x" || line == "\x18") return 0x18;
    return 0;
}

std::string trimmed(std::string s) {
    while (!s.empty() && (s.back() == '\r' || s.back() == ' ' || s.back() == '\t')) s.pop_back();
    size_t i = 0;
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t')) ++i;
    return s.substr(i);
}

class Console {
  public:
    Console(GrblController& c, std::FILE* out, const ConsoleOptions& o) : c_(c), out_(out), o_(o) {}

    /// One line from the operator; false: leave.
    bool handle(const std::string& raw) {
        std::string line = trimmed(raw);
        if (line.empty()) return true;
        if (line == "exit" || line == "quit") return false;
        if (line == "history") {
            for (size_t i = 0; i < history_.size(); ++i)
                fmt::print(out_, "{:4}  {}\n", i + 1, history_[i]);
            return true;
        }
        remember(line);
        ++sent_;
        if (char k = realtime_key(line)) {
            c_.send_realtime(k);
            return true;
        }
        try {
            if (line == "$H" || line == "$h") {
                c_.home();
                fmt::print(out_, "ok (homed)\n");
                return true;
            }
            GrblReply r = c_.send_line(line);
            for (const auto& b : r.body) fmt::print(out_, "{}\n", explain_controller_line(b));
            fmt::print(out_, "ok\n");
        } catch (const GrblCommandError& e) {
            fmt::print(out_, "error:{} ({})\n", e.code(), grbl_error_text(e.code()));
        } catch (const GrblAlarmError& e) {
            fmt::print(out_, "{}\n", e.what());
        }
        return true;
    }

    /// Shows what the controller says by itself for up to `wait`.
    void listen(std::chrono::milliseconds wait) {
        c_.listen(wait, [&](const GrblLine& l) {
            if (l.kind == GrblLineKind::Ok || l.kind == GrblLineKind::Empty) return;
            fmt::print(out_, "{}\n", explain_controller_line(l.text));
        });
        std::fflush(out_);
    }

    int sent() const { return sent_; }
    void prompt() {
        if (o_.prompt) fmt::print(out_, "> ");
        std::fflush(out_);
    }

  private:
    void remember(const std::string& line) {
        history_.push_back(line);
        if (o_.history_file.empty()) return;
        std::ofstream f(o_.history_file, std::ios::app);
        f << line << '\n';  // best effort: a console without a history file still works
    }

    GrblController& c_;
    std::FILE* out_;
    const ConsoleOptions& o_;
    std::vector<std::string> history_;
    int sent_ = 0;
};

}  // namespace

int run_console(GrblController& controller, int in_fd, std::FILE* out,
                const ConsoleOptions& options) {
    Console console(controller, out, options);
    const auto& b = controller.banner();
    fmt::print(out,
               "connected to {} at {} ({}); ? status, ! hold, ~ cycle start, ^X reset, history, "
               "exit\n",
               controller.config().name, controller.config().address,
               b ? b->firmware + " " + b->version : "GRBL");
    console.prompt();
    std::string pending;
    for (;;) {
        pollfd p{in_fd, POLLIN, 0};
        int rc = ::poll(&p, 1, 50);
        if (rc > 0 && (p.revents & (POLLIN | POLLHUP))) {
            char buf[512];
            ssize_t n = ::read(in_fd, buf, sizeof buf);
            if (n <= 0) {
                if (!pending.empty()) console.handle(pending);
                console.listen(std::chrono::milliseconds(200));
                break;
            }
            pending.append(buf, static_cast<size_t>(n));
            size_t nl;
            bool leave = false;
            while (!leave && (nl = pending.find('\n')) != std::string::npos) {
                std::string line = pending.substr(0, nl);
                pending.erase(0, nl + 1);
                leave = !console.handle(line);
                console.listen(std::chrono::milliseconds(50));
                console.prompt();
            }
            if (leave) break;
        }
        console.listen(std::chrono::milliseconds(50));
    }
    return console.sent();
}

}  // namespace btf
