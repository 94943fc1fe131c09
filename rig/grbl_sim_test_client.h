// A bare line client for the simulated board's tests: the real transport (pty or TCP) with
// nothing of the streamer in between, so that a test sees every line the board sends, in
// order, and can tell silence from an answer.
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "rig/transport.h"

namespace btf::test {

class RawClient {
  public:
    using ms = std::chrono::milliseconds;

    explicit RawClient(const std::string& address) : link_(open_transport(address, 115200)) {}

    Transport& link() { return *link_; }
    void send(const std::string& bytes) { link_->write(bytes); }
    void line(const std::string& text) { send(text + "\n"); }

    /// The next line, or "" with `timed_out` set.
    std::string next(ms timeout = ms(2000)) {
        auto r = link_->read_line(timeout);
        timed_out_ = r.status != ReadStatus::Line;
        return timed_out_ ? std::string() : r.line;
    }
    bool timed_out() const { return timed_out_; }

    /// Lines up to and including the first one `last` accepts (or all until the timeout).
    std::vector<std::string> until(const std::function<bool(const std::string&)>& last,
                                   ms timeout = ms(3000)) {
        std::vector<std::string> out;
        auto end = std::chrono::steady_clock::now() + timeout;
        while (std::chrono::steady_clock::now() < end) {
            auto left = std::chrono::duration_cast<ms>(end - std::chrono::steady_clock::now());
            std::string l = next(std::max(left, ms(1)));
            if (timed_out_) break;
            out.push_back(l);
            if (last(l)) return out;
        }
        timed_out_ = true;
        return out;
    }

    /// Sends a line and returns what came back up to its ok / error:N (or an ALARM).
    std::vector<std::string> reply(const std::string& text, ms timeout = ms(3000)) {
        line(text);
        return until([](const std::string& l) { return is_answer(l); }, timeout);
    }
    /// The last line of reply(): "ok", "error:N", "ALARM:N", or "" when nothing came.
    std::string answer(const std::string& text, ms timeout = ms(3000)) {
        auto r = reply(text, timeout);
        return r.empty() || !is_answer(r.back()) ? std::string() : r.back();
    }

    /// '?' and the status report that answers it ("" when none comes).
    std::string status(ms timeout = ms(1000)) {
        send("?");
        auto r = until([](const std::string& l) { return l.starts_with("<"); }, timeout);
        return r.empty() || !r.back().starts_with("<") ? std::string() : r.back();
    }

    /// True when nothing arrives for `quiet`; the lines that did arrive go to `got`.
    bool silent(ms quiet, std::vector<std::string>* got = nullptr) {
        std::string l = next(quiet);
        if (timed_out_) return true;
        if (got) got->push_back(l);
        return false;
    }

    /// Waits (polling with '?') until the report shows `state` ("Idle", "Hold:0", ...).
    std::string wait_state(const std::string& state, ms timeout = ms(5000)) {
        auto end = std::chrono::steady_clock::now() + timeout;
        std::string s;
        while (std::chrono::steady_clock::now() < end) {
            s = status();
            if (s.starts_with("<" + state + "|")) return s;
            std::this_thread::sleep_for(ms(10));
        }
        return s;
    }

    static bool is_answer(const std::string& l) {
        return l == "ok" || l.starts_with("error:") || l.starts_with("ALARM:");
    }

  private:
    std::unique_ptr<Transport> link_;
    bool timed_out_ = false;
};

/// The MPos (or WPos) numbers of a status report.
inline std::vector<double> report_position(const std::string& report) {
    std::vector<double> v;
    auto p = report.find("Pos:");
    if (p == std::string::npos) return v;
    std::string s = report.substr(p + 4, report.find('|', p) - p - 4);
    size_t i = 0;
    while (i <= s.size()) {
        size_t j = s.find(',', i);
        if (j == std::string::npos) j = s.size();
        v.push_back(std::stod(s.substr(i, j - i)));
        i = j + 1;
    }
    return v;
}

/// True when the report has the field `name:` (e.g. "Bf", "WCO", "Pn").
inline bool has_field(const std::string& report, const std::string& name) {
    return report.find("|" + name + ":") != std::string::npos;
}

}  // namespace btf::test
