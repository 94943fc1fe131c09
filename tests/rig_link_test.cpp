// End-to-end: the real `btf rig status` against hostile peers on loopback TCP (a stream of
// bytes that never ends its line, a flood of lines that are not GRBL's): each is a clear link
// fault within the command's deadline, and the program's memory stays flat.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "rig/grbl_simulator.h"
#include "rig/rig_model.h"

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <functional>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

/// A loopback listener that feeds every client with `feed` (called until it returns false or
/// the client goes away), one client at a time, until destroyed.
class Peer {
  public:
    explicit Peer(std::function<bool(int)> feed) : feed_(std::move(feed)) {
        server_ = ::socket(AF_INET, SOCK_STREAM, 0);
        REQUIRE(server_ >= 0);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        REQUIRE(::bind(server_, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
        REQUIRE(::listen(server_, 4) == 0);
        socklen_t len = sizeof addr;
        ::getsockname(server_, reinterpret_cast<sockaddr*>(&addr), &len);
        port_ = ntohs(addr.sin_port);
        thread_ = std::thread([this] { serve(); });
    }
    ~Peer() {
        stop_ = true;
        thread_.join();
        ::close(server_);
    }
    std::string address() const { return "tcp:127.0.0.1:" + std::to_string(port_); }

  private:
    void serve() {
        while (!stop_) {
            pollfd p{server_, POLLIN, 0};
            if (::poll(&p, 1, 50) <= 0) continue;
            int client = ::accept(server_, nullptr, nullptr);
            if (client < 0) continue;
            while (!stop_ && feed_(client)) {
            }
            ::close(client);
        }
    }
    std::function<bool(int)> feed_;
    int server_ = -1, port_ = 0;
    std::thread thread_;
    std::atomic<bool> stop_{false};
};

struct Finished {
    int status = -1;  ///< exit status; 128 + signal when killed
    std::string output;
    double seconds = 0;
    long max_rss_kib = 0;
};

/// A `btf` process started by start_btf, its output on `fd`.
struct Running {
    pid_t pid = -1;
    int fd = -1;
    Clock::time_point t0;
};

Running start_btf(const std::vector<std::string>& args) {
    const std::string exe = std::string(BTF_BINARY_DIR) + "/bin/btf";
    int out[2];
    REQUIRE(::pipe(out) == 0);
    std::vector<std::string> all = {exe};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    Running r;
    r.t0 = Clock::now();
    r.pid = ::fork();
    REQUIRE(r.pid >= 0);
    if (r.pid == 0) {
        ::dup2(out[1], 1);
        ::dup2(out[1], 2);
        ::close(out[0]);
        ::execv(exe.c_str(), argv.data());
        ::_exit(127);
    }
    ::close(out[1]);
    r.fd = out[0];
    return r;
}

/// Waits for the process to end (killing it after `limit`): its output, time and peak memory.
Finished finish(const Running& r, std::chrono::seconds limit) {
    Finished f;
    bool killed = false;
    for (;;) {
        pollfd p{r.fd, POLLIN, 0};
        if (::poll(&p, 1, 100) > 0) {
            char buf[4096];
            ssize_t n = ::read(r.fd, buf, sizeof buf);
            if (n <= 0) break;
            f.output.append(buf, size_t(n));
        }
        if (!killed && Clock::now() - r.t0 > limit) {
            ::kill(r.pid, SIGKILL);
            killed = true;
        }
    }
    ::close(r.fd);
    int status = 0;
    rusage use{};
    ::wait4(r.pid, &status, 0, &use);
    f.seconds = std::chrono::duration<double>(Clock::now() - r.t0).count();
    f.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    f.max_rss_kib = use.ru_maxrss;
    return f;
}

/// Runs `btf args...` to the end (killed after `limit`).
Finished run_btf(const std::vector<std::string>& args, std::chrono::seconds limit) {
    return finish(start_btf(args), limit);
}

Finished rig_status(const Peer& peer) {
    return run_btf({"rig", "status", "--controller", "main=" + peer.address(), "--connect-wait",
                    "0.5", "--reply-timeout", "2"},
                   std::chrono::seconds(60));
}

}  // namespace

namespace {
/// What "memory flat" allows above the baseline: 16 MiB, or 64 under AddressSanitizer, which
/// keeps freed blocks in its quarantine (scripts/sanitize.sh sets BTF_SANITIZED).
long rss_margin_kib() {
    return (std::getenv("BTF_SANITIZED") ? 64 : 16) * 1024;
}
}  // namespace

TEST_CASE("btf rig status: hostile TCP peers are link faults within the deadline, memory flat") {
    // The bounds below are loose multiples of the 2 s reply timeout: they catch a link that
    // hangs on hostile input, not a slow machine (once 10.4 s at load 7 for the stream case).
    // The baseline: a peer that says nothing and hangs up.
    Peer silent([](int) { return false; });
    Finished base = rig_status(silent);
    INFO(base.output);
    CHECK(base.status == 1);

    SECTION("bytes without a line end, as fast as loopback takes them") {
        Peer stream([](int fd) {
            static const std::string chunk(65536, 'x');
            return ::send(fd, chunk.data(), chunk.size(), MSG_NOSIGNAL) > 0;
        });
        Finished f = rig_status(stream);
        INFO(f.output);
        CHECK(f.status == 1);
        CHECK(f.seconds < 20);
        CHECK_THAT(f.output, Catch::Contains("btf: error: main: " + stream.address()) &&
                                 Catch::Contains("more than 4096 bytes without a line end") &&
                                 Catch::Contains("not a GRBL controller"));
        CHECK(f.max_rss_kib < base.max_rss_kib + rss_margin_kib());
    }

    SECTION("a flood of lines that are not GRBL's") {
        Peer flood([](int fd) {
            static const std::string lines = [] {
                std::string s;
                while (s.size() < 65536) s += "noise noise noise\r\n";
                return s;
            }();
            return ::send(fd, lines.data(), lines.size(), MSG_NOSIGNAL) > 0;
        });
        Finished f = rig_status(flood);
        INFO(f.output);
        CHECK(f.status == 1);
        CHECK(f.seconds < 20);
        // Which limit is met first depends on how fast the flood comes (a loaded machine):
        // the reply's 1 MiB, or the deadline of the replies themselves.
        CHECK_THAT(f.output, (Catch::Contains("btf: error: main: " + flood.address()) &&
                              Catch::Contains("KiB of lines before the reply")) ||
                                 Catch::Contains("no GRBL controller answers"));
        CHECK(f.max_rss_kib < base.max_rss_kib + rss_margin_kib());
    }

    SECTION("a trickle without a line end: the reply deadline holds") {
        Peer trickle([](int fd) {
            std::this_thread::sleep_for(5ms);
            return ::send(fd, "x", 1, MSG_NOSIGNAL) > 0;
        });
        Finished f = rig_status(trickle);
        INFO(f.output);
        CHECK(f.status == 1);
        CHECK(f.seconds < 25);
        CHECK_THAT(f.output, Catch::Contains("no GRBL controller answers"));
    }
}

TEST_CASE("btf rig goto, home and jog: SIGTERM during the motion stops the board at once") {
    for (std::string command : {"goto", "home", "jog"}) {
        INFO("btf rig " << command);
        bool homing = command == "home", jog = command == "jog";
        btf::GrblSimulatorOptions o = btf::simulator_for_rig(btf::load_rig("arm4"), "main");
        o.time_scale = 1;  // real speed: the motion takes seconds
        o.homing_enabled = homing;
        btf::GrblSimulator sim(o);
        std::vector<std::string> args = {
            "rig", command, "--controller", "main=" + sim.address(), "--connect-wait", "0.2"};
        if (command == "goto")
            args.insert(args.end(), {"--trust-position", "--ignore-settings", "--view", "60,90",
                                     "--light", "30,200"});
        if (jog)  // 300 degrees at 200 deg/min: a minute and a half
            args.insert(args.end(), {"--trust-position", "--ignore-settings", "turntable", "300",
                                     "--feed", "200"});
        Running r = start_btf(args);
        btf::GrblState moving = homing ? btf::GrblState::Home
                                : jog  ? btf::GrblState::Jog
                                       : btf::GrblState::Run;
        while (sim.state() != moving && Clock::now() - r.t0 < std::chrono::seconds(30))
            std::this_thread::sleep_for(5ms);
        REQUIRE(sim.state() == moving);
        std::this_thread::sleep_for(300ms);
        auto signalled = Clock::now();
        ::kill(r.pid, SIGTERM);
        Finished f = finish(r, std::chrono::seconds(60));
        double took = std::chrono::duration<double>(Clock::now() - signalled).count();
        INFO(f.output);
        CHECK(f.status == 1);
        CHECK(took < 3.0);
        CHECK(sim.state() != btf::GrblState::Run);
        CHECK(sim.state() != btf::GrblState::Home);
        CHECK(sim.state() != btf::GrblState::Jog);
        if (jog) {  // a jog is cancelled, not reset: the board is idle and keeps its position
            CHECK(sim.state() == btf::GrblState::Idle);
            CHECK_THAT(f.output, Catch::Contains("stopped by the operator: jog cancelled"));
        } else {
            CHECK_THAT(f.output, Catch::Contains("stopped by the operator") &&
                                     Catch::Contains("soft reset sent"));
        }
    }
}
