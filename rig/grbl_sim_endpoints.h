// Where a simulated GRBL controller is reached: a pseudo-terminal (optionally behind a
// symlink) and/or a loopback TCP listener serving one client at a time, with the wake-up pipe
// that lets another thread interrupt the controller thread's wait. A client opening the pty
// is noticed (as an Arduino notices DTR), as well as a TCP client connecting.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <string_view>

#include "rig/unique_fd.h"

namespace btf {

class SimEndpoints {
  public:
    using Clock = std::chrono::steady_clock;

    struct Config {
        bool pty = true;
        std::string pty_link;  ///< optional symlink to the pty slave
        bool tcp = false;
        int tcp_port = 0;  ///< 0: any free port
    };

    /// Opens the endpoints. Throws btf::Error, or InputError("--pty-link").
    explicit SimEndpoints(Config config);
    ~SimEndpoints();  ///< closes everything, removes the pty link
    SimEndpoints(const SimEndpoints&) = delete;
    SimEndpoints& operator=(const SimEndpoints&) = delete;

    /// The pty link, or the slave path when there is no link ("" without a pty).
    std::string pty_path() const;
    int tcp_port() const { return port_; }

    /// Sends bytes to the pty client and the TCP client. What a slow reader has not taken yet
    /// waits (the firmware's serial write waits too); with nobody holding the pty open they
    /// are dropped, so the boot banner of a board nobody listens to is lost, as on a real one.
    void write(std::string_view bytes);
    /// Hangs up on the client: closes the TCP connection, and replaces the pty by a new one
    /// (like a USB adapter re-enumerating: a new device node).
    void drop_connection();

    /// What wait() found ready.
    struct Ready {
        bool wake = false, pty = false, listener = false, client = false;
        bool pty_events = false;  ///< the pty's slave was opened or closed
        bool any() const { return wake || pty || listener || client || pty_events; }
    };
    /// Waits until a peer sends something, a client connects, wake() is called, or `until`.
    /// Call it from one thread only: the one that also calls serve() and drop_connection().
    Ready wait(Clock::time_point until);
    /// Handles what wait() found: a client that opened the pty or a new TCP client (replacing
    /// the previous one) is announced to `on_connect`, then bytes read go to `on_bytes`.
    void serve(const Ready& ready, const std::function<void(std::string_view)>& on_bytes,
               const std::function<void()>& on_connect);
    /// Interrupts a wait() in progress (from any thread).
    void wake();

  private:
    void open_pty();
    void open_tcp();
    void link_pty();
    /// Reads everything available; false when a socket peer has gone away.
    bool read_all(int fd, bool socket, const std::function<void(std::string_view)>& on_bytes);
    /// Sends what the output queues hold, as far as the peers take it.
    void flush();
    /// Reads the pty's open/close notifications; true when a client opened it.
    bool read_pty_events();

    Config config_;
    UniqueFd wake_read_, wake_write_;
    UniqueFd master_, held_slave_;
    UniqueFd pty_watch_;  ///< inotify on the slave's node: IN_OPEN / IN_CLOSE
    int pty_clients_ = 0;
    std::string slave_path_;
    UniqueFd listener_, client_;
    std::string pty_out_, tcp_out_;  ///< output a peer has not taken yet
    int port_ = 0;
};

}  // namespace btf
