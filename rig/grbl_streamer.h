// The GRBL line streamer: sends G-code and '$' lines over a Transport and matches each `ok` /
// `error:N` to its line (replies come in order), either one line at a time (send-and-wait,
// the default: a rig is limited by its motion, not by the link) or by character counting
// against the controller's receive buffer. It stops and reports on the first error, clears
// grblHAL's error latch, and turns ALARM:N, unexpected resets, hang-ups and silence into
// explained errors. Real-time bytes (? ! ~ 0x18) bypass the queue.
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"
#include "rig/grbl_protocol.h"
#include "rig/transport.h"

namespace btf {

enum class StreamMode { SendAndWait, CharacterCounting };

/// A line the controller rejected with error:N.
class GrblCommandError : public Error {
  public:
    GrblCommandError(const std::string& message, int code, std::string line)
        : Error(message), code_(code), line_(std::move(line)) {}
    int code() const { return code_; }
    const std::string& line() const { return line_; }

  private:
    int code_;
    std::string line_;
};

/// The controller raised ALARM:N.
class GrblAlarmError : public Error {
  public:
    GrblAlarmError(const std::string& message, int code) : Error(message), code_(code) {}
    int code() const { return code_; }

  private:
    int code_;
};

/// The link failed: no reply in time, the peer hung up, the controller reset by itself, or
/// what arrives is not a controller's talk (a line without end, a flood of unknown lines).
class GrblLinkError : public Error {
  public:
    enum class Kind { Timeout, HangUp, Reset, Garbage };
    GrblLinkError(const std::string& message, Kind kind) : Error(message), kind_(kind) {}
    Kind kind() const { return kind_; }

  private:
    Kind kind_;
};

/// What came back for one line: its `ok` plus the lines before it that belong to it
/// ($$ settings, [GC:..], [VER:..], [MSG:..]).
struct GrblReply {
    std::string line;
    std::vector<std::string> body;
};

/// The most text gathered for one reply ($$, $I, $#, a console's $ES): far above what any
/// firmware sends, small enough that a peer flooding lines cannot eat the memory.
inline constexpr size_t kMaxReplyBytes = 1 << 20;

class GrblStreamer {
  public:
    using Clock = std::chrono::steady_clock;
    using Listener = std::function<void(const GrblLine&)>;

    struct Options {
        std::string name = "controller";  ///< for messages
        StreamMode mode = StreamMode::SendAndWait;
        int rx_buffer_bytes = 128;  ///< GRBL 1.1's serial receive buffer
        std::chrono::milliseconds reply_timeout{5000};
    };

    GrblStreamer(Transport& transport, Options options);

    /// Sees every line received (status reports, messages, alarms, ...).
    void set_listener(Listener listener) { listener_ = std::move(listener); }
    const Options& options() const { return options_; }
    void set_rx_buffer_bytes(int n) { options_.rx_buffer_bytes = n; }

    /// Sends one line and waits (at most `timeout`) for its reply. On error:N clears the
    /// error latch and throws GrblCommandError.
    GrblReply command(const std::string& line, std::chrono::milliseconds timeout);
    GrblReply command(const std::string& line) { return command(line, options_.reply_timeout); }

    /// Sends lines in the configured mode and waits for all replies. On the first error:N
    /// stops sending, collects the replies of lines already in flight, clears the latch and
    /// throws GrblCommandError naming the offending line.
    void stream(const std::vector<std::string>& lines);

    /// Sends a line without waiting; its reply is collected by later waits (wait_all, pump).
    void send_async(const std::string& line);
    /// Sends one line in the configured mode without waiting for motion: send-and-wait waits
    /// for its ok; character counting waits only until it fits the receive buffer. Throws on
    /// an error:N that has arrived by then (for this or an earlier line).
    void enqueue(const std::string& line);
    /// Waits for every line in flight; throws like stream() on an error.
    void wait_all(std::chrono::milliseconds timeout);

    /// Sends a real-time command byte ('?', '!', '~', 0x18).
    void realtime(char c);

    /// Reads and dispatches lines until `done()` is true or `deadline` passes (returns false).
    /// Throws GrblAlarmError on ALARM:N, GrblLinkError on hang-up, on a banner nobody
    /// asked for (the controller reset itself, e.g. a USB reconnect), and on garbage: a line
    /// longer than kMaxLineBytes, or more than kMaxReplyBytes of lines for one reply.
    bool pump(Clock::time_point deadline, const std::function<bool()>& done);

    /// Like pump(), but also asks for a status report every `poll` and throws GrblLinkError
    /// when nothing at all arrives for `watchdog` (a controller that went silent).
    bool pump_watched(Clock::time_point deadline, const std::function<bool()>& done,
                      std::chrono::milliseconds poll, std::chrono::milliseconds watchdog);

    /// A blank line: GRBL answers ok; grblHAL also clears its error latch.
    void clear_error_latch();

    /// Forgets the lines in flight (their replies will never come).
    void drop_pending();

    /// After a soft reset: replies of lines in flight will never come. A banner is expected.
    void begin_reset();
    /// True once a banner arrived (after begin_reset, or at connect).
    bool banner_seen() const { return banner_.has_value(); }
    const std::optional<GrblBanner>& banner() const { return banner_; }
    void forget_banner() { banner_.reset(); }
    /// Whether a banner is expected (a reset we asked for) or means an unexpected reset.
    void expect_banner(bool expected) { expect_banner_ = expected; }

    /// The most recent status report, and how many have arrived so far.
    const std::optional<GrblStatus>& last_status() const { return status_; }
    long status_count() const { return status_count_; }
    /// The most recent [MSG:...] text.
    const std::string& last_message() const { return last_message_; }
    size_t in_flight() const { return pending_.size(); }

  private:
    struct Pending {
        std::string line;
        size_t bytes = 0;
        bool done = false;
        int error = 0;
        std::vector<std::string> body;
        size_t body_bytes = 0;
    };
    void send_line(const std::string& line);
    void dispatch(const std::string& text);
    [[noreturn]] void throw_garbage(const std::string& what);
    void drain_finished();
    [[noreturn]] void throw_command_error(const Pending& p, const std::string& suffix);
    size_t bytes_in_flight() const;
    size_t capacity() const;

    Transport& transport_;
    Options options_;
    Listener listener_;
    std::deque<Pending> pending_;
    std::vector<Pending> finished_;
    std::optional<GrblStatus> status_;
    long status_count_ = 0;
    std::optional<GrblBanner> banner_;
    bool expect_banner_ = false;
    std::string last_message_;
    long lines_received_ = 0;
};

}  // namespace btf
