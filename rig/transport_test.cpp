#include "rig/transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "core/error.h"

using namespace btf;
using namespace std::chrono_literals;

namespace {

// A pty pair made by the test: `master` plays the controller, the slave path is the address.
struct PtyPair {
    int master = -1;
    std::string slave;
    PtyPair() {
        master = posix_openpt(O_RDWR | O_NOCTTY);
        REQUIRE(master >= 0);
        REQUIRE(grantpt(master) == 0);
        REQUIRE(unlockpt(master) == 0);
        slave = ptsname(master);
    }
    ~PtyPair() {
        if (master >= 0) ::close(master);
    }
    void send(const std::string& s) const {
        REQUIRE(::write(master, s.data(), s.size()) == (ssize_t)s.size());
    }
    std::string receive() const {
        char buf[256];
        for (int i = 0; i < 100; ++i) {
            ssize_t n = ::read(master, buf, sizeof buf);
            if (n > 0) return std::string(buf, n);
            usleep(10000);
        }
        return "";
    }
};

}  // namespace

TEST_CASE("parse_controller_address: tcp, serial paths, ptys and bad input") {
    auto t = parse_controller_address("tcp:127.0.0.1:2323");
    CHECK(t.kind == AddressKind::Tcp);
    CHECK(t.host == "127.0.0.1");
    CHECK(t.port == 2323);
    auto v6 = parse_controller_address("tcp:[::1]:23");
    CHECK(v6.host == "::1");
    CHECK(v6.port == 23);
    CHECK(parse_controller_address("/dev/ttyUSB0").kind == AddressKind::Serial);
    CHECK_THROWS_WITH(parse_controller_address("tcp:host:0"),
                      Catch::Contains("port must be 1..65535"));
    CHECK_THROWS_WITH(parse_controller_address("tcp:host"),
                      Catch::Contains("expected tcp:HOST:PORT"));
    CHECK_THROWS_WITH(parse_controller_address("COM3"), Catch::Contains("address 'COM3'"));

    PtyPair pty;
    CHECK(is_pseudo_terminal(pty.slave));
    CHECK(parse_controller_address(pty.slave).kind == AddressKind::Pty);
    // Through a symlink, as `btf rig simulate --pty-link` publishes it.
    auto link =
        std::filesystem::temp_directory_path() / ("btf-pty-link-" + std::to_string(getpid()));
    std::filesystem::remove(link);
    std::filesystem::create_symlink(pty.slave, link);
    CHECK(parse_controller_address(link.string()).kind == AddressKind::Pty);
    std::filesystem::remove(link);
    CHECK_FALSE(is_pseudo_terminal("/dev/null"));
}

TEST_CASE("termios transport over a real pty: lines, CRLF, timeout, hang-up") {
    PtyPair pty;
    auto t = open_transport(pty.slave, 115200);
    pty.send("Grbl 1.1h ['$' for help]\r\nok\r\n\r\nerror:2\rpartial");
    auto r = t->read_line(1000ms);
    CHECK(r.status == ReadStatus::Line);
    CHECK(r.line == "Grbl 1.1h ['$' for help]");
    CHECK(t->read_line(1000ms).line == "ok");
    r = t->read_line(1000ms);  // a genuinely empty line (CRLF CRLF) is reported
    CHECK(r.status == ReadStatus::Line);
    CHECK(r.line.empty());
    CHECK(t->read_line(1000ms).line == "error:2");
    auto start = std::chrono::steady_clock::now();
    r = t->read_line(100ms);  // "partial" has no terminator yet
    CHECK(r.status == ReadStatus::Timeout);
    CHECK(std::chrono::steady_clock::now() - start >= 90ms);
    pty.send("\n");
    CHECK(t->read_line(1000ms).line == "partial");

    t->write("G0 X1\n");
    CHECK(pty.receive() == "G0 X1\n");

    pty.send("stale\r\n");
    usleep(20000);
    t->discard_input();
    pty.send("fresh\r\n");
    CHECK(t->read_line(1000ms).line == "fresh");

    ::close(pty.master);
    pty.master = -1;
    CHECK(t->read_line(1000ms).status == ReadStatus::HangUp);
    CHECK_THROWS_WITH(t->write("?"), Catch::Contains("closed"));
}

TEST_CASE("TCP transport on loopback: lines, timeout, hang-up, refused connection") {
    int server = ::socket(AF_INET, SOCK_STREAM, 0);
    REQUIRE(server >= 0);
    sockaddr_in addr{};
    addr.sin_family = AF_INET;
    addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    REQUIRE(::bind(server, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
    REQUIRE(::listen(server, 1) == 0);
    socklen_t len = sizeof addr;
    ::getsockname(server, reinterpret_cast<sockaddr*>(&addr), &len);
    int port = ntohs(addr.sin_port);

    auto t = open_transport("tcp:127.0.0.1:" + std::to_string(port), 115200);
    int peer = ::accept(server, nullptr, nullptr);
    REQUIRE(peer >= 0);
    std::string msg = "<Idle|MPos:0.000,0.000,0.000|FS:0,0>\r\nok\r\n";
    REQUIRE(::send(peer, msg.data(), msg.size(), 0) == (ssize_t)msg.size());
    CHECK(t->read_line(1000ms).line == "<Idle|MPos:0.000,0.000,0.000|FS:0,0>");
    CHECK(t->read_line(1000ms).line == "ok");
    CHECK(t->read_line(50ms).status == ReadStatus::Timeout);
    t->write("$$\n");
    char buf[16];
    ssize_t n = ::recv(peer, buf, sizeof buf, 0);
    CHECK(std::string(buf, n > 0 ? n : 0) == "$$\n");
    ::close(peer);
    CHECK(t->read_line(1000ms).status == ReadStatus::HangUp);
    ::close(server);

    // Nobody listens on the port any more.
    CHECK_THROWS_WITH(open_transport("tcp:127.0.0.1:" + std::to_string(port), 115200, 500ms),
                      Catch::Contains("cannot connect"));
}

TEST_CASE("libserialport backend: lists ports, refuses a missing port and (0.1.1) a pty") {
    CHECK_NOTHROW(list_serial_ports());
    CHECK_THROWS_WITH(open_transport("/dev/ttyBTFKIT_NO_SUCH_PORT", 115200),
                      Catch::Contains("/dev/ttyBTFKIT_NO_SUCH_PORT"));
    // The reason ptys get the termios backend: libserialport cannot open them.
    PtyPair pty;
    CHECK_THROWS_AS(open_serial_port(pty.slave, 115200), Error);
    CHECK_THROWS_WITH(open_serial_port("/dev/null", 0), Catch::Contains("baud rate must be > 0"));
}

namespace {

/// A loopback listener whose first client is fed by `feed` on a thread of its own until the
/// client goes away or the test ends.
class HostilePeer {
  public:
    explicit HostilePeer(std::function<bool(int)> feed) {
        server_ = ::socket(AF_INET, SOCK_STREAM, 0);
        REQUIRE(server_ >= 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        REQUIRE(::bind(server_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
        REQUIRE(::listen(server_, 1) == 0);
        socklen_t len = sizeof addr;
        ::getsockname(server_, reinterpret_cast<sockaddr*>(&addr), &len);
        port_ = ntohs(addr.sin_port);
        thread_ = std::thread([this, feed] {
            int peer = ::accept(server_, nullptr, nullptr);
            if (peer < 0) return;
            while (!stop_ && feed(peer)) {
            }
            ::close(peer);
        });
    }
    ~HostilePeer() {
        stop_ = true;
        ::shutdown(server_, SHUT_RDWR);
        thread_.join();
        ::close(server_);
    }
    std::string address() const { return "tcp:127.0.0.1:" + std::to_string(port_); }
    std::atomic<bool> stop_{false};

  private:
    int server_ = -1, port_ = 0;
    std::thread thread_;
};

bool send_all(int fd, const std::string& s) {
    return ::send(fd, s.data(), s.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(s.size());
}

}  // namespace

TEST_CASE("a peer that streams bytes without a line end: Overlong, and the deadline holds") {
    std::atomic<bool> finish{false};
    HostilePeer peer([&](int fd) {
        if (finish) {
            send_all(fd, "\r\nok\r\n");
            std::this_thread::sleep_for(10ms);
            return false;
        }
        return send_all(fd, std::string(8192, 'x'));
    });
    auto t = open_transport(peer.address(), 115200);
    auto start = std::chrono::steady_clock::now();
    auto r = t->read_line(5000ms);
    CHECK(r.status == ReadStatus::Overlong);
    CHECK(r.line.empty());
    // The rest of that endless line is dropped as it comes, and the deadline holds although
    // bytes never stop arriving.
    auto t0 = std::chrono::steady_clock::now();
    r = t->read_line(200ms);
    auto took = std::chrono::steady_clock::now() - t0;
    CHECK(r.status == ReadStatus::Timeout);
    CHECK(took >= 190ms);
    CHECK(took < 1500ms);
    CHECK(std::chrono::steady_clock::now() - start < 3000ms);
    // Once the line ends, what follows reads as lines again.
    finish = true;
    r = t->read_line(2000ms);
    while (r.status == ReadStatus::Timeout) r = t->read_line(2000ms);
    CHECK(r.status == ReadStatus::Line);
    CHECK(r.line == "ok");
}

TEST_CASE("a line of exactly kMaxLineBytes is a line, one byte more is Overlong") {
    std::string full(kMaxLineBytes, 'a');
    int sent = 0;
    HostilePeer peer([&](int fd) {
        if (sent++ == 0) send_all(fd, full + "\n" + full + "b\nnext\n");
        std::this_thread::sleep_for(20ms);
        return true;
    });
    auto t = open_transport(peer.address(), 115200);
    auto r = t->read_line(2000ms);
    REQUIRE(r.status == ReadStatus::Line);
    CHECK(r.line == full);
    CHECK(t->read_line(2000ms).status == ReadStatus::Overlong);
    r = t->read_line(2000ms);
    CHECK(r.status == ReadStatus::Line);
    CHECK(r.line == "next");
}
