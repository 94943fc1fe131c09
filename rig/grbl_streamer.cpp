#include "rig/grbl_streamer.h"

#include <fmt/format.h>

#include <algorithm>

namespace btf {

namespace {
using std::chrono::milliseconds;

double seconds(milliseconds ms) {
    return static_cast<double>(ms.count()) / 1000.0;
}
}  // namespace

GrblStreamer::GrblStreamer(Transport& transport, Options options)
    : transport_(transport), options_(std::move(options)) {}

size_t GrblStreamer::bytes_in_flight() const {
    size_t n = 0;
    for (const auto& p : pending_) n += p.bytes;
    return n;
}

void GrblStreamer::send_line(const std::string& line) {
    if (line.find_first_of("\r\n") != std::string::npos)
        throw Error(fmt::format("{}: internal: line contains a line break", options_.name));
    // LF only: GRBL treats CR and LF each as a line end, so CRLF would add an empty line.
    transport_.write(line + "\n");
    pending_.push_back(Pending{line, line.size() + 1, false, 0, {}, 0});
}

void GrblStreamer::send_async(const std::string& line) {
    send_line(line);
}

void GrblStreamer::realtime(char c) {
    transport_.write(std::string_view(&c, 1));
}

void GrblStreamer::dispatch(const std::string& text) {
    ++lines_received_;
    GrblLine l = parse_grbl_line(text);
    if (listener_) listener_(l);
    switch (l.kind) {
        case GrblLineKind::Ok:
        case GrblLineKind::Error:
            if (pending_.empty()) return;  // e.g. the reply to a line sent before a reset
            pending_.front().done = true;
            pending_.front().error = l.kind == GrblLineKind::Error ? l.code : 0;
            finished_.push_back(std::move(pending_.front()));
            pending_.pop_front();
            return;
        case GrblLineKind::Alarm: {
            std::string during =
                pending_.empty() ? "" : fmt::format(" while running '{}'", pending_.front().line);
            pending_.clear();
            throw GrblAlarmError(fmt::format("{}: ALARM:{} ({}){}", options_.name, l.code,
                                             grbl_alarm_text(l.code), during),
                                 l.code);
        }
        case GrblLineKind::Status:
            status_ = std::move(l.status);
            ++status_count_;
            return;
        case GrblLineKind::Banner: {
            banner_ = l.banner;
            if (expect_banner_) {
                // A reset we asked for: begin_reset() already dropped the lines it cut off;
                // lines sent since are answered after the banner.
                expect_banner_ = false;
                return;
            }
            size_t lost = pending_.size();
            pending_.clear();
            throw GrblLinkError(
                fmt::format("{}: the controller reset unexpectedly ('{}'){}; positions are "
                            "no longer trusted",
                            options_.name, text,
                            lost ? fmt::format(", {} line(s) in flight were lost", lost) : ""),
                GrblLinkError::Kind::Reset);
        }
        case GrblLineKind::Feedback:
            if (l.feedback.tag == "MSG") last_message_ = l.feedback.body;
            [[fallthrough]];
        case GrblLineKind::Setting:
        case GrblLineKind::Unknown:
            if (pending_.empty()) return;
            pending_.front().body_bytes += text.size() + 1;
            if (pending_.front().body_bytes > kMaxReplyBytes)
                throw_garbage(fmt::format(
                    "more than {} KiB of lines before the reply to {}", kMaxReplyBytes / 1024,
                    pending_.front().line.empty() ? "a blank line"
                                                  : "'" + pending_.front().line + "'"));
            pending_.front().body.push_back(text);
            return;
        case GrblLineKind::Empty:
            return;
    }
}

void GrblStreamer::throw_garbage(const std::string& what) {
    size_t lost = pending_.size();
    pending_.clear();
    throw GrblLinkError(
        fmt::format("{}: {} sent {} (line noise, a wrong baud rate, or not a GRBL controller); "
                    "the link is out of step{}",
                    options_.name, transport_.address(), what,
                    lost ? fmt::format(", {} line(s) unanswered", lost) : ""),
        GrblLinkError::Kind::Garbage);
}

bool GrblStreamer::pump(Clock::time_point deadline, const std::function<bool()>& done) {
    while (!done()) {
        auto left = std::chrono::duration_cast<milliseconds>(deadline - Clock::now());
        if (left.count() <= 0) return false;
        ReadResult r = transport_.read_line(left);
        if (r.status == ReadStatus::HangUp) {
            size_t lost = pending_.size();
            pending_.clear();
            throw GrblLinkError(
                fmt::format("{}: connection lost ({} hung up){}", options_.name,
                            transport_.address(),
                            lost ? fmt::format(", {} line(s) unanswered", lost) : ""),
                GrblLinkError::Kind::HangUp);
        }
        if (r.status == ReadStatus::Overlong)
            throw_garbage(fmt::format("more than {} bytes without a line end", kMaxLineBytes));
        if (r.status == ReadStatus::Timeout) return done();
        dispatch(r.line);
    }
    return true;
}

bool GrblStreamer::pump_watched(Clock::time_point deadline, const std::function<bool()>& done,
                                milliseconds poll, milliseconds watchdog) {
    auto last_heard = Clock::now();
    long heard = lines_received_;
    while (!done()) {
        auto now = Clock::now();
        if (now >= deadline) return false;
        if (lines_received_ != heard) {
            heard = lines_received_;
            last_heard = now;
        }
        if (now - last_heard > watchdog)
            throw GrblLinkError(
                fmt::format("{}: the controller stopped answering (nothing received for "
                            "{:.1f} s, not even status reports){}",
                            options_.name, seconds(watchdog),
                            pending_.empty()
                                ? ""
                                : fmt::format("; waiting for '{}'", pending_.front().line)),
                GrblLinkError::Kind::Timeout);
        realtime('?');
        pump(std::min(deadline, Clock::now() + poll), done);
    }
    return true;
}

void GrblStreamer::throw_command_error(const Pending& p, const std::string& suffix) {
    clear_error_latch();
    throw GrblCommandError(fmt::format("{}: '{}' rejected: error:{} ({}){}", options_.name, p.line,
                                       p.error, grbl_error_text(p.error), suffix),
                           p.error, p.line);
}

GrblReply GrblStreamer::command(const std::string& line, milliseconds timeout) {
    if (!pending_.empty()) wait_all(timeout);
    finished_.clear();
    send_line(line);
    if (!pump(Clock::now() + timeout, [&] { return pending_.empty(); })) {
        pending_.clear();
        throw GrblLinkError(fmt::format("{}: no reply to '{}' within {:.1f} s", options_.name, line,
                                        seconds(timeout)),
                            GrblLinkError::Kind::Timeout);
    }
    if (finished_.empty())
        throw GrblLinkError(fmt::format("{}: the reply to '{}' was lost", options_.name, line),
                            GrblLinkError::Kind::Reset);
    Pending p = std::move(finished_.back());
    finished_.clear();
    if (p.error) throw_command_error(p, "");
    return GrblReply{p.line, std::move(p.body)};
}

void GrblStreamer::wait_all(milliseconds timeout) {
    while (!pending_.empty()) {
        size_t before = pending_.size();
        // Each reply restarts the clock: a long queue of moves may take long in total.
        if (!pump(Clock::now() + timeout, [&] { return pending_.size() < before; })) {
            std::string line = pending_.front().line;
            pending_.clear();
            throw GrblLinkError(fmt::format("{}: no reply to '{}' within {:.1f} s", options_.name,
                                            line, seconds(timeout)),
                                GrblLinkError::Kind::Timeout);
        }
    }
    drain_finished();
}

void GrblStreamer::drain_finished() {
    std::vector<Pending> done = std::move(finished_);
    finished_.clear();
    for (size_t i = 0; i < done.size(); ++i) {
        if (!done[i].error) continue;
        size_t later = done.size() - i - 1, rejected = 0;
        for (size_t j = i + 1; j < done.size(); ++j) rejected += done[j].error != 0;
        std::string suffix;
        if (later)
            suffix = fmt::format("; {} later line(s) were already sent: {} rejected, {} accepted",
                                 later, rejected, later - rejected);
        throw_command_error(done[i], suffix);
    }
}

void GrblStreamer::enqueue(const std::string& line) {
    if (options_.mode == StreamMode::SendAndWait) {
        command(line);
        return;
    }
    if (line.size() + 1 > capacity())
        throw Error(
            fmt::format("{}: line '{}' is longer than the controller's {}-byte "
                        "receive buffer",
                        options_.name, line, options_.rx_buffer_bytes));
    while (!pending_.empty() && bytes_in_flight() + line.size() + 1 > capacity()) {
        size_t before = pending_.size();
        if (!pump(Clock::now() + options_.reply_timeout, [&] { return pending_.size() < before; }))
            throw GrblLinkError(fmt::format("{}: no reply to '{}' within {:.1f} s", options_.name,
                                            pending_.front().line, seconds(options_.reply_timeout)),
                                GrblLinkError::Kind::Timeout);
    }
    for (const auto& f : finished_)
        if (f.error) {
            wait_all(options_.reply_timeout);
            return;  // wait_all threw
        }
    send_line(line);
}

void GrblStreamer::stream(const std::vector<std::string>& lines) {
    if (!pending_.empty()) wait_all(options_.reply_timeout);
    finished_.clear();
    for (const auto& line : lines) {
        if (options_.mode == StreamMode::CharacterCounting && line.size() + 1 > capacity())
            throw Error(
                fmt::format("{}: line '{}' is longer than the controller's {}-byte "
                            "receive buffer",
                            options_.name, line, options_.rx_buffer_bytes));
        auto fits = [&] {
            if (options_.mode == StreamMode::SendAndWait) return pending_.empty();
            return bytes_in_flight() + line.size() + 1 <= capacity();
        };
        while (!fits()) {
            size_t before = pending_.size();
            if (!pump(Clock::now() + options_.reply_timeout,
                      [&] { return pending_.size() < before; }))
                throw GrblLinkError(
                    fmt::format("{}: no reply to '{}' within {:.1f} s", options_.name,
                                pending_.front().line, seconds(options_.reply_timeout)),
                    GrblLinkError::Kind::Timeout);
        }
        bool failed = false;
        for (const auto& f : finished_) failed |= f.error != 0;
        if (failed) break;  // stop sending; report below with what was in flight
        send_line(line);
    }
    wait_all(options_.reply_timeout);
}

void GrblStreamer::clear_error_latch() {
    finished_.clear();
    send_line("");
    size_t before = pending_.size();
    if (!pump(Clock::now() + options_.reply_timeout, [&] { return pending_.size() < before; }))
        throw GrblLinkError(fmt::format("{}: no reply to a blank line within {:.1f} s",
                                        options_.name, seconds(options_.reply_timeout)),
                            GrblLinkError::Kind::Timeout);
    finished_.clear();
}

size_t GrblStreamer::capacity() const {
    // GRBL's receive buffer is a ring that keeps one slot free: 128 bytes hold 127.
    return static_cast<size_t>(std::max(options_.rx_buffer_bytes - 1, 1));
}

void GrblStreamer::drop_pending() {
    pending_.clear();
    finished_.clear();
}

void GrblStreamer::begin_reset() {
    pending_.clear();
    finished_.clear();
    banner_.reset();
    expect_banner_ = true;
}

}  // namespace btf
