#include "rig/grbl_sim_endpoints.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/inotify.h>
#include <sys/socket.h>
#include <termios.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/error.h"

namespace btf {

namespace {

/// What waits for a slow reader before output is dropped (a client that never reads).
constexpr size_t kOutputQueue = 1 << 20;

}  // namespace

SimEndpoints::SimEndpoints(Config config) : config_(std::move(config)) {
    int wake[2];
    if (::pipe2(wake, O_NONBLOCK | O_CLOEXEC) != 0) throw Error("simulator: pipe failed");
    wake_read_.reset(wake[0]);
    wake_write_.reset(wake[1]);
    if (config_.pty) {
        open_pty();
        link_pty();
    }
    if (config_.tcp) open_tcp();
}

SimEndpoints::~SimEndpoints() {
    if (config_.pty_link.empty()) return;
    std::error_code ec;
    if (std::filesystem::is_symlink(std::filesystem::symlink_status(config_.pty_link)))
        std::filesystem::remove(config_.pty_link, ec);
}

std::string SimEndpoints::pty_path() const {
    return config_.pty_link.empty() ? slave_path_ : config_.pty_link;
}

void SimEndpoints::open_pty() {
    UniqueFd master(::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (!master.valid() || ::grantpt(master.get()) != 0 || ::unlockpt(master.get()) != 0)
        throw Error(
            fmt::format("simulator: cannot create a pseudo-terminal: {}", std::strerror(errno)));
    char name[128];
    if (::ptsname_r(master.get(), name, sizeof name) != 0) throw Error("simulator: ptsname failed");
    // Holding the slave open keeps the master from seeing a hang-up (and spinning in poll)
    // while no client is connected; it also carries the raw settings.
    UniqueFd slave(::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
    if (!slave.valid()) throw Error(fmt::format("simulator: cannot open {}", name));
    termios t{};
    ::tcgetattr(slave.get(), &t);
    ::cfmakeraw(&t);
    ::tcsetattr(slave.get(), TCSANOW, &t);
    // Opens of the slave by clients (ours above came first) are seen through inotify: even
    // a close and an immediate reopen, which the master's hang-up state would not show.
    UniqueFd watch(::inotify_init1(IN_NONBLOCK | IN_CLOEXEC));
    if (!watch.valid() ||
        ::inotify_add_watch(watch.get(), name, IN_OPEN | IN_CLOSE_WRITE | IN_CLOSE_NOWRITE) < 0)
        throw Error(fmt::format("simulator: cannot watch {}: {}", name, std::strerror(errno)));
    master_ = std::move(master);
    held_slave_ = std::move(slave);
    pty_watch_ = std::move(watch);
    pty_clients_ = 0;
    slave_path_ = name;
}

// Points the link at the current slave; replaced atomically so that a client never finds it
// missing.
void SimEndpoints::link_pty() {
    if (config_.pty_link.empty()) return;
    namespace fs = std::filesystem;
    fs::path link(config_.pty_link), tmp(config_.pty_link + ".tmp");
    std::error_code ec;
    if (fs::exists(fs::symlink_status(link)) && !fs::is_symlink(fs::symlink_status(link)))
        throw InputError(config_.pty_link, "exists and is not a symlink");
    fs::remove(tmp, ec);
    fs::create_symlink(slave_path_, tmp, ec);
    if (!ec) fs::rename(tmp, link, ec);
    if (ec)
        throw InputError("pty link",
                         fmt::format("cannot link {}: {}", config_.pty_link, ec.message()));
}

void SimEndpoints::open_tcp() {
    listener_.reset(::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0));
    int one = 1;
    ::setsockopt(listener_.get(), SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only, never exposed
    addr.sin_port = htons(static_cast<uint16_t>(config_.tcp_port));
    if (::bind(listener_.get(), reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
        ::listen(listener_.get(), 2) != 0)
        throw Error(fmt::format("simulator: cannot listen on 127.0.0.1:{}: {}", config_.tcp_port,
                                std::strerror(errno)));
    socklen_t len = sizeof addr;
    ::getsockname(listener_.get(), reinterpret_cast<sockaddr*>(&addr), &len);
    port_ = ntohs(addr.sin_port);
}

// The firmware's serial write waits while its transmit buffer is full: nothing it sends is
// lost while someone reads. Here the rest waits in a queue, sent as the peer reads; only a
// peer that stops reading altogether loses what goes beyond kOutputQueue.
void SimEndpoints::write(std::string_view bytes) {
    auto queue = [&](std::string& q) {
        if (q.size() + bytes.size() <= kOutputQueue) q.append(bytes);
    };
    if (master_.valid() && pty_clients_ > 0) queue(pty_out_);
    if (client_.valid()) queue(tcp_out_);
    flush();
}

void SimEndpoints::flush() {
    auto send = [](int fd, std::string& q, bool socket) {
        while (!q.empty()) {
            ssize_t r = socket ? ::send(fd, q.data(), q.size(), MSG_NOSIGNAL | MSG_DONTWAIT)
                               : ::write(fd, q.data(), q.size());
            if (r <= 0) return;
            q.erase(0, static_cast<size_t>(r));
        }
    };
    if (master_.valid()) send(master_.get(), pty_out_, false);
    if (client_.valid()) send(client_.get(), tcp_out_, true);
}

void SimEndpoints::drop_connection() {
    client_.reset();
    tcp_out_.clear();
    pty_out_.clear();
    if (!master_.valid()) return;
    // The link moves to the new pty before the old one closes, so a client reconnecting at
    // once finds it.
    UniqueFd old_master = std::move(master_), old_slave = std::move(held_slave_);
    open_pty();
    link_pty();
}

SimEndpoints::Ready SimEndpoints::wait(Clock::time_point until) {
    pollfd fds[5];  // wake, pty, pty events, listener, client
    bool* flags[5];
    Ready ready;
    int n = 0;
    auto watch = [&](const UniqueFd& fd, bool& flag, bool out = false) {
        if (!fd.valid()) return;
        fds[n] = {fd.get(), static_cast<short>(POLLIN | (out ? POLLOUT : 0)), 0};
        flags[n++] = &flag;
    };
    watch(wake_read_, ready.wake);
    watch(master_, ready.pty, !pty_out_.empty());
    watch(pty_watch_, ready.pty_events);
    watch(listener_, ready.listener);
    watch(client_, ready.client, !tcp_out_.empty());
    auto left = std::max(until - Clock::now(), Clock::duration::zero());
    auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    timespec ts{};
    ts.tv_sec = ns / 1000000000;
    ts.tv_nsec = ns % 1000000000;
    if (::ppoll(fds, n, &ts, nullptr) <= 0) return ready;
    for (int i = 0; i < n; ++i) *flags[i] = fds[i].revents != 0;
    return ready;
}

bool SimEndpoints::read_all(int fd, bool socket,
                            const std::function<void(std::string_view)>& on_bytes) {
    char buf[512];
    for (;;) {
        ssize_t r =
            socket ? ::recv(fd, buf, sizeof buf, MSG_DONTWAIT) : ::read(fd, buf, sizeof buf);
        if (r > 0) {
            on_bytes(std::string_view(buf, static_cast<size_t>(r)));
            continue;
        }
        return !(r == 0 && socket);  // EOF on a socket: the client went away
    }
}

bool SimEndpoints::read_pty_events() {
    bool opened = false;
    alignas(inotify_event) char buf[4096];
    for (;;) {
        ssize_t r = ::read(pty_watch_.get(), buf, sizeof buf);
        if (r <= 0) return opened;
        for (ssize_t off = 0; off < r;) {
            const auto* e = reinterpret_cast<const inotify_event*>(buf + off);
            if (e->mask & IN_OPEN) {
                ++pty_clients_;
                opened = true;
            }
            if (e->mask & (IN_CLOSE_WRITE | IN_CLOSE_NOWRITE))
                pty_clients_ = std::max(0, pty_clients_ - 1);
            if (pty_clients_ == 0) pty_out_.clear();  // nobody left to read it
            off += static_cast<ssize_t>(sizeof(inotify_event) + e->len);
        }
    }
}

void SimEndpoints::serve(const Ready& ready, const std::function<void(std::string_view)>& on_bytes,
                         const std::function<void()>& on_connect) {
    if (ready.wake) {
        char c;
        while (::read(wake_read_.get(), &c, 1) > 0) {
        }
    }
    if (ready.pty_events && read_pty_events()) on_connect();
    if (ready.pty && master_.valid()) read_all(master_.get(), false, on_bytes);
    if (ready.listener) {
        UniqueFd c(::accept4(listener_.get(), nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC));
        if (c.valid()) {
            client_ = std::move(c);  // one client at a time
            tcp_out_.clear();
            on_connect();
        }
    }
    if (ready.client && client_.valid() && !read_all(client_.get(), true, on_bytes)) {
        client_.reset();
        tcp_out_.clear();
    }
    flush();
}

void SimEndpoints::wake() {
    char c = 1;
    ssize_t r = ::write(wake_write_.get(), &c, 1);
    (void)r;
}

}  // namespace btf
