#include "rig/grbl_simulator.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <deque>
#include <filesystem>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "core/error.h"
#include "rig/motion.h"

namespace btf {

// ---------------------------------------------------------------------------------------------
// Fault specs

std::vector<GrblFault> parse_fault_spec(const std::string& spec) {
    std::vector<GrblFault> faults;
    auto trim = [](std::string s) {
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.erase(0, 1);
        while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
        return s;
    };
    size_t start = 0;
    while (start <= spec.size()) {
        size_t end = spec.find(';', start);
        std::string item = trim(spec.substr(start, end == std::string::npos ? end : end - start));
        start = end == std::string::npos ? spec.size() + 1 : end + 1;
        if (item.empty()) continue;
        auto fail = [&](const std::string& what) -> void {
            throw InputError("--fault", fmt::format("'{}': {}", item, what));
        };
        std::string kind = item.substr(0, item.find(':'));
        GrblFault f;
        if (kind == "drop")
            f.kind = GrblFault::Kind::Drop;
        else if (kind == "error")
            f.kind = GrblFault::Kind::Error, f.code = 20;
        else if (kind == "alarm")
            f.kind = GrblFault::Kind::Alarm, f.code = 1;
        else if (kind == "garbage")
            f.kind = GrblFault::Kind::Garbage;
        else if (kind == "stall")
            f.kind = GrblFault::Kind::Stall, f.seconds = 3600;
        else if (kind == "lose-steps")
            f.kind = GrblFault::Kind::LoseSteps;
        else
            fail("unknown fault kind '" + kind +
                 "' (expected drop, error, alarm, garbage, stall or lose-steps)");
        std::string args = item.size() > kind.size() ? item.substr(kind.size() + 1) : "";
        size_t a = 0;
        while (a < args.size()) {
            size_t comma = args.find(',', a);
            std::string kv = trim(args.substr(a, comma == std::string::npos ? comma : comma - a));
            a = comma == std::string::npos ? args.size() : comma + 1;
            auto eq = kv.find('=');
            if (eq == std::string::npos) fail("expected key=value, got '" + kv + "'");
            std::string key = kv.substr(0, eq), value = kv.substr(eq + 1);
            char* endp = nullptr;
            double num = std::strtod(value.c_str(), &endp);
            bool numeric = !value.empty() && *endp == '\0';
            auto need_number = [&] {
                if (!numeric) fail("key '" + key + "' needs a number, got '" + value + "'");
            };
            if (key == "match") {
                f.match = value;
            } else if (key == "line" || key == "nth" || key == "code") {
                need_number();
                if (num < 1 || num != std::floor(num))
                    fail("'" + key + "' must be an integer >= 1");
                (key == "line" ? f.line : key == "nth" ? f.nth : f.code) = static_cast<int>(num);
            } else if (key == "seconds") {
                need_number();
                if (!(num > 0)) fail("'seconds' must be > 0");
                f.seconds = num;
            } else if (key == "deg") {
                need_number();
                f.deg = num;
            } else if (key == "axis") {
                if (value.size() != 1 ||
                    std::string_view("XYZABC").find(value[0]) == std::string_view::npos)
                    fail("'axis' must be one of X Y Z A B C");
                f.axis = value[0];
            } else {
                fail("unknown key '" + key + "' (line, match, nth, code, seconds, axis, deg)");
            }
        }
        if (f.line == 0 && f.match.empty()) fail("needs line=N or match=TEXT");
        if (f.kind == GrblFault::Kind::LoseSteps && f.deg == 0) fail("needs deg=D (non-zero)");
        faults.push_back(f);
    }
    return faults;
}

GrblSimulatorOptions simulator_for_rig(const RigModel& rig, const std::string& controller,
                                       const std::string& letters) {
    if (!rig.controller(controller)) {
        std::string known;
        for (const auto& c : rig.controllers) known += (known.empty() ? "" : ", ") + c.name;
        throw InputError("--controller", fmt::format("rig '{}' has no controller '{}' (known: {})",
                                                     rig.name, controller, known));
    }
    GrblSimulatorOptions o;
    for (Axis a : kAllAxes) {
        const AxisSpec& s = rig.axis(a);
        if (s.controller != controller) continue;
        if (!letters.empty() && letters.find(s.letter) == std::string::npos) continue;
        SimulatedAxis sa;
        sa.letter = s.letter;
        sa.steps_per_deg = s.steps_per_deg;
        sa.max_rate_deg_per_min = s.max_rate_deg_per_min;
        sa.accel_deg_per_s2 = s.accel_deg_per_s2;
        sa.travel_deg = s.max_deg - s.min_deg;
        o.axes.push_back(sa);
    }
    for (char c : letters) {
        if (std::string_view("XYZABC").find(c) == std::string_view::npos)
            throw InputError("--axes", fmt::format("'{}' is not a GRBL axis letter (XYZABC)", c));
        bool have = false;
        for (const auto& a : o.axes) have |= a.letter == c;
        if (!have) o.axes.push_back(SimulatedAxis{c});
    }
    if (o.axes.empty())
        throw InputError("--controller", fmt::format("controller '{}' drives no axis of rig '{}'",
                                                     controller, rig.name));
    return o;
}

// ---------------------------------------------------------------------------------------------
// The controller

namespace {

using Clock = std::chrono::steady_clock;
constexpr std::string_view kAxisOrder = "XYZABC";

std::string coords(const std::vector<double>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.3f}", i ? "," : "", v[i]);
    return s;
}

/// A queued motion: a G0/G1 target, or the homing cycle.
struct Block {
    std::vector<double> target;
    bool rapid = true;
    double feed_deg_per_min = 0;
    bool homing = false;
    int alarm_code = 0;                           ///< injected ALARM halfway through
    std::vector<std::pair<size_t, double>> lose;  ///< injected lost steps at the end
    Clock::time_point queued;
};

/// The motion being executed: position = start + dir * s(t), t in rig (unscaled) seconds.
struct Segment {
    Block block;
    std::vector<double> start, dir;
    TrapezoidProfile profile;
    bool decel = false;  ///< a feed-hold ramp down from v0 at accel a
    double v0 = 0, a = 0;
    Clock::time_point t0;
    double alarm_at = -1;

    double duration() const { return decel ? v0 / a : profile.duration(); }
    double distance_at(double t) const {
        if (!decel) return profile.distance_at(t);
        t = std::clamp(t, 0.0, duration());
        return v0 * t - 0.5 * a * t * t;
    }
    double speed_at(double t) const {
        if (decel) return std::max(0.0, v0 - a * t);
        const auto& p = profile;
        if (t <= 0 || t >= p.duration()) return 0;
        if (t < p.t_accel) return p.accel * t;
        if (t < p.t_accel + p.t_cruise) return p.peak_rate;
        return p.accel * (p.duration() - t);
    }
    std::vector<double> position_at(double t) const {
        double s = distance_at(t);
        std::vector<double> p = start;
        for (size_t i = 0; i < p.size(); ++i) p[i] += dir[i] * s;
        return p;
    }
};

struct ParsedLine {
    int error = 0;
    int motion = -1;  ///< 0 or 1 when given
    bool g53 = false, g4 = false;
    int distance = -1;  ///< 90 or 91
    int coolant = -1;   ///< 7, 8 or 9
    int aux = -1;       ///< 62..65
    std::optional<double> f, p;
    std::map<size_t, double> axes;
};

}  // namespace

struct GrblSimulator::Impl {
    GrblSimulatorOptions opt;
    std::string letters;  // board axes, GRBL order
    std::map<int, double> settings;
    double K = 1;

    mutable std::mutex m;
    std::thread thread;
    int wake[2] = {-1, -1};
    int master = -1, held_slave = -1;
    std::string slave_path;
    int listen_fd = -1, client_fd = -1, port = 0;
    Clock::time_point t_start = Clock::now();
    bool stop = false;

    // Controller state.
    GrblState state = GrblState::Idle;
    int hold_sub = 0;
    bool critical = false;  // "Reset to continue": ignores lines until 0x18
    int latched = 0;
    std::vector<double> pos, phys_off, wco, planned;
    bool absolute = true;
    int motion_mode = 0;
    double feed = 0;
    std::deque<Block> queue;
    std::optional<Segment> seg;
    Clock::time_point prev_end{};
    std::string rx;
    std::optional<std::pair<std::string, std::vector<GrblFault>>> held;  // waiting to run
    bool dwelling = false;
    Clock::time_point dwell_until{};
    bool stalled = false, capturing = false;
    Clock::time_point stall_until{};
    std::string stalled_output;
    long line_no = 0;
    std::vector<int> match_counts;
    bool flood = false, mist = false;
    std::set<int> aux_on;
    bool report_accessories_next = true;
    std::vector<SimulatedOutputEvent> events;
    long status_reports = 0;
    int drops = 0;

    size_t n() const { return letters.size(); }
    AxisDynamics dynamics(size_t i) const {
        return {settings.at(110 + static_cast<int>(i)) / 60.0,
                settings.at(120 + static_cast<int>(i))};
    }

    // --- output ---------------------------------------------------------------------------
    void raw_write(const std::string& bytes) {
        if (master >= 0) {
            ssize_t r = ::write(master, bytes.data(), bytes.size());
            (void)r;  // a full pty nobody reads: drop, as a UART would
        }
        if (client_fd >= 0)
            ::send(client_fd, bytes.data(), bytes.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    void emit(const std::string& line) {
        if (capturing) {
            stalled_output += line + "\r\n";
            return;
        }
        raw_write(line + "\r\n");
    }

    void record(const std::string& output, bool on) {
        double t = std::chrono::duration<double>(Clock::now() - t_start).count();
        events.push_back({t, output, on});
        report_accessories_next = true;
    }

    void banner() {
        emit("");
        emit(opt.banner);
        if (state == GrblState::Alarm) emit("[MSG:'$H'|'$X' to unlock]");
    }

    // --- endpoints ------------------------------------------------------------------------
    void open_pty() {
        master = ::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (master < 0 || ::grantpt(master) != 0 || ::unlockpt(master) != 0)
            throw Error(fmt::format("simulator: cannot create a pseudo-terminal: {}",
                                    std::strerror(errno)));
        char name[128];
        if (::ptsname_r(master, name, sizeof name) != 0) throw Error("simulator: ptsname failed");
        slave_path = name;
        // Holding the slave open keeps the master from seeing a hang-up (and spinning in
        // poll) while no client is connected; it also carries the raw settings.
        held_slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
        if (held_slave < 0) throw Error(fmt::format("simulator: cannot open {}", slave_path));
        termios t{};
        ::tcgetattr(held_slave, &t);
        ::cfmakeraw(&t);
        ::tcsetattr(held_slave, TCSANOW, &t);
        if (!opt.pty_link.empty()) {
            namespace fs = std::filesystem;
            fs::path link(opt.pty_link), tmp(opt.pty_link + ".tmp");
            std::error_code ec;
            if (fs::exists(fs::symlink_status(link)) && !fs::is_symlink(fs::symlink_status(link)))
                throw InputError("--pty-link", opt.pty_link + " exists and is not a symlink");
            fs::remove(tmp, ec);
            fs::create_symlink(slave_path, tmp, ec);
            if (!ec) fs::rename(tmp, link, ec);
            if (ec)
                throw InputError("--pty-link",
                                 fmt::format("cannot link {}: {}", opt.pty_link, ec.message()));
        }
    }
    void close_pty() {
        if (master >= 0) ::close(master);
        if (held_slave >= 0) ::close(held_slave);
        master = held_slave = -1;
    }
    void open_tcp() {
        listen_fd = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
        int one = 1;
        ::setsockopt(listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
        sockaddr_in addr{};
        addr.sin_family = AF_INET;
        addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);  // loopback only, never exposed
        addr.sin_port = htons(static_cast<uint16_t>(opt.tcp_port));
        if (::bind(listen_fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
            ::listen(listen_fd, 2) != 0)
            throw Error(fmt::format("simulator: cannot listen on 127.0.0.1:{}: {}", opt.tcp_port,
                                    std::strerror(errno)));
        socklen_t len = sizeof addr;
        ::getsockname(listen_fd, reinterpret_cast<sockaddr*>(&addr), &len);
        port = ntohs(addr.sin_port);
    }
    void drop_connection() {
        ++drops;
        rx.clear();
        held.reset();
        if (client_fd >= 0) ::close(client_fd);
        client_fd = -1;
        if (master >= 0) {
            close_pty();
            open_pty();  // like a USB adapter re-enumerating: a new device node
        }
    }

    // --- motion ---------------------------------------------------------------------------
    bool motion_busy() const { return seg.has_value() || !queue.empty(); }

    void start_segment(Block b, Clock::time_point t0) {
        Segment s;
        s.start = pos;
        s.t0 = t0;
        std::vector<double> delta(n());
        std::vector<AxisDynamics> dyn(n());
        for (size_t i = 0; i < n(); ++i) dyn[i] = dynamics(i);
        if (b.homing) {
            double pulloff = settings.at(27), seek = settings.at(25) / 60.0;
            bool found = true;
            for (size_t i = 0; i < n(); ++i) {
                double phys = pos[i] + phys_off[i];
                found &= std::abs(phys) <= 1.5 * settings.at(130 + static_cast<int>(i));
                delta[i] = pulloff - phys;
                dyn[i].max_rate = seek;
            }
            if (!found) b.alarm_code = 9;
        } else {
            for (size_t i = 0; i < n(); ++i) delta[i] = b.target[i] - pos[i];
        }
        PathLimits lim = coordinated_limits(delta, dyn);
        s.dir.assign(n(), 0.0);
        if (lim.length > 0) {
            for (size_t i = 0; i < n(); ++i) s.dir[i] = delta[i] / lim.length;
            double rate =
                b.rapid || b.homing ? lim.rate : std::min(lim.rate, b.feed_deg_per_min / 60.0);
            s.profile = trapezoid_profile(lim.length, rate, lim.accel);
        }
        if (b.alarm_code) s.alarm_at = b.homing ? s.duration() : 0.5 * s.duration();
        s.block = std::move(b);
        seg = std::move(s);
    }

    Clock::time_point real_time(const Segment& s, double rig_t) const {
        return s.t0 + std::chrono::duration_cast<Clock::duration>(
                          std::chrono::duration<double>(rig_t / K));
    }
    double rig_elapsed(const Segment& s, Clock::time_point now) const {
        return std::chrono::duration<double>(now - s.t0).count() * K;
    }
    std::vector<double> current_pos(Clock::time_point now) const {
        return seg ? seg->position_at(rig_elapsed(*seg, now)) : pos;
    }

    void raise_alarm(int code, std::vector<double> at) {
        pos = std::move(at);
        planned = pos;
        seg.reset();
        queue.clear();
        held.reset();
        dwelling = false;
        state = GrblState::Alarm;
        emit(fmt::format("ALARM:{}", code));
        if (code == 1 || code == 2) {
            emit("[MSG:Reset to continue]");
            critical = true;
        }
    }

    void update(Clock::time_point now) {
        for (;;) {
            if (!seg) {
                if (queue.empty() || state == GrblState::Hold || state == GrblState::Alarm) break;
                Block b = std::move(queue.front());
                queue.pop_front();
                auto t0 = std::max(b.queued, prev_end);
                start_segment(std::move(b), t0);
                if (seg->block.homing)
                    state = GrblState::Home;
                else
                    state = GrblState::Run;
            }
            double t = rig_elapsed(*seg, now);
            if (seg->alarm_at >= 0 && t >= seg->alarm_at) {
                raise_alarm(seg->block.alarm_code, seg->position_at(seg->alarm_at));
                break;
            }
            if (t < seg->duration()) break;
            Segment done = std::move(*seg);
            seg.reset();
            pos = done.position_at(done.duration());
            prev_end = real_time(done, done.duration());
            if (!done.decel)
                for (auto [axis, d] : done.block.lose) pos[axis] += d;
            if (done.block.homing) {
                for (size_t i = 0; i < n(); ++i) {
                    phys_off[i] = settings.at(27);
                    pos[i] = 0;
                }
                planned = pos;
                state = GrblState::Idle;
                emit("ok");  // $H answers when the cycle is complete
            } else if (done.decel) {
                hold_sub = 0;
                Block rest = done.block;
                rest.queued = now;
                queue.push_front(std::move(rest));
            }
        }
        if (state == GrblState::Run || state == GrblState::Idle)
            state = motion_busy() ? GrblState::Run : GrblState::Idle;
    }

    void feed_hold(Clock::time_point now) {
        if (state == GrblState::Idle) {
            state = GrblState::Hold;
            hold_sub = 0;
        }
        if (state != GrblState::Run || !seg || seg->decel) return;
        double t = rig_elapsed(*seg, now);
        Segment d;
        d.block = seg->block;
        d.block.alarm_code = 0;
        d.start = seg->position_at(t);
        d.dir = seg->dir;
        d.decel = true;
        d.v0 = seg->speed_at(t);
        d.a = seg->profile.accel > 0 ? seg->profile.accel : 1;
        d.t0 = now;
        seg = std::move(d);
        state = GrblState::Hold;
        hold_sub = 1;
    }

    void resume(Clock::time_point now) {
        if (state != GrblState::Hold || hold_sub != 0) return;
        state = GrblState::Idle;
        prev_end = now;
        update(now);
    }

    void soft_reset(Clock::time_point now) {
        bool moving = seg.has_value() && state != GrblState::Hold;
        seg.reset();
        queue.clear();
        held.reset();
        rx.clear();
        dwelling = stalled = capturing = false;
        stalled_output.clear();
        latched = 0;
        critical = false;
        planned = pos;
        absolute = true;
        motion_mode = 0;
        if (flood) record("flood", flood = false);
        if (mist) record("mist", mist = false);
        for (int p : aux_on) record(fmt::format("aux{}", p), false);
        aux_on.clear();
        if (moving) {
            state = GrblState::Alarm;
            emit("ALARM:3");
        } else if (state != GrblState::Alarm) {
            state = GrblState::Idle;
        }
        (void)now;
        banner();
    }

    std::string status_report(Clock::time_point now) {
        std::string st = std::string(grbl_state_name(state));
        if (state == GrblState::Hold) st += fmt::format(":{}", hold_sub);
        auto p = current_pos(now);
        bool wpos = settings.at(10) == 0;
        if (wpos)
            for (size_t i = 0; i < n(); ++i) p[i] -= wco[i];
        int free_blocks = opt.planner_blocks - static_cast<int>(queue.size()) - (seg ? 1 : 0);
        double speed = seg ? seg->speed_at(rig_elapsed(*seg, now)) * 60.0 : 0;
        std::string s = fmt::format("<{}|{}:{}|Bf:{},{}|FS:{:.0f},0", st, wpos ? "WPos" : "MPos",
                                    coords(p), std::max(free_blocks, 0),
                                    opt.rx_buffer_bytes - static_cast<int>(rx.size()), speed);
        // Like GRBL: WCO and the overrides appear only in some reports (and accessories,
        // "A:", only with the overrides, right after they change).
        if (status_reports % 10 == 0) s += "|WCO:" + coords(wco);
        if (status_reports % 10 == 0 || report_accessories_next) {
            s += "|Ov:100,100,100";
            std::string acc = std::string(flood ? "F" : "") + (mist ? "M" : "");
            if (!acc.empty()) s += "|A:" + acc;
            report_accessories_next = false;
        }
        ++status_reports;
        return s + ">";
    }

    // --- lines ----------------------------------------------------------------------------
    static std::string normalize(const std::string& raw) {
        std::string s;
        bool comment = false;
        for (char c : raw) {
            if (c == '(')
                comment = true;
            else if (c == ')')
                comment = false;
            else if (c == ';')
                break;
            else if (!comment && !std::isspace(static_cast<unsigned char>(c)))
                s += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        }
        return s;
    }

    ParsedLine parse_gcode(const std::string& s) const {
        ParsedLine pl;
        std::set<char> seen;
        size_t i = 0;
        while (i < s.size() && !pl.error) {
            char letter = s[i++];
            if (!std::isalpha(static_cast<unsigned char>(letter))) {
                pl.error = 1;
                break;
            }
            size_t j = i;
            while (j < s.size() && (std::isdigit(static_cast<unsigned char>(s[j])) || s[j] == '.' ||
                                    s[j] == '-' || s[j] == '+'))
                ++j;
            char* end = nullptr;
            std::string num = s.substr(i, j - i);
            double v = std::strtod(num.c_str(), &end);
            if (num.empty() || *end != '\0') {
                pl.error = 2;
                break;
            }
            i = j;
            if (letter != 'G' && letter != 'M' && !seen.insert(letter).second) {
                pl.error = 25;
                break;
            }
            auto axis = letters.find(letter);
            if (letter == 'G') {
                if (v == 0 || v == 1) {
                    if (pl.motion >= 0) pl.error = 21;
                    pl.motion = static_cast<int>(v);
                } else if (v == 4)
                    pl.g4 = true;
                else if (v == 53)
                    pl.g53 = true;
                else if (v == 90 || v == 91) {
                    if (pl.distance >= 0) pl.error = 21;
                    pl.distance = static_cast<int>(v);
                } else if (v == 17 || v == 21 || v == 54 || v == 94) {
                } else
                    pl.error = 20;
            } else if (letter == 'M') {
                if (v == 7 || v == 8 || v == 9)
                    pl.coolant = static_cast<int>(v);
                else if (v >= 62 && v <= 65 && v == std::floor(v))
                    pl.aux = static_cast<int>(v);
                else
                    pl.error = 20;
            } else if (letter == 'F') {
                pl.f = v;
            } else if (letter == 'P') {
                pl.p = v;
            } else if (letter == 'N') {
            } else if (axis != std::string::npos && kAxisOrder.find(letter) != std::string::npos) {
                pl.axes[axis] = v;
            } else {
                pl.error = 20;
            }
        }
        if (!pl.error && pl.g4 && !pl.p) pl.error = 28;
        if (!pl.error && pl.aux >= 0 && !pl.p) pl.error = 28;
        if (!pl.error && pl.f && *pl.f < 0) pl.error = 4;
        if (!pl.error && pl.p && *pl.p < 0) pl.error = 4;
        return pl;
    }

    enum class Outcome { Done, Wait };

    Outcome run_gcode(const std::string& s, const std::vector<GrblFault>& faults,
                      Clock::time_point now) {
        if (state == GrblState::Alarm) {
            error(9);
            return Outcome::Done;
        }
        ParsedLine pl = parse_gcode(s);
        if (pl.error) {
            error(pl.error);
            return Outcome::Done;
        }
        bool sync = pl.g4 || pl.coolant >= 0 || pl.aux == 62 || pl.aux == 63;
        if (sync && motion_busy()) return Outcome::Wait;
        bool moves = !pl.axes.empty();
        int free_blocks = opt.planner_blocks - static_cast<int>(queue.size()) - (seg ? 1 : 0);
        if (moves && free_blocks <= 0) return Outcome::Wait;
        int mode = pl.motion >= 0 ? pl.motion : motion_mode;
        if (moves && mode == 1 && !pl.f && feed <= 0) {
            error(22);
            return Outcome::Done;
        }
        // Execute in GRBL's order: feed, coolant, aux, dwell, distance mode, motion.
        if (pl.f) feed = *pl.f;
        if (pl.coolant == 8 && !flood) record("flood", flood = true);
        if (pl.coolant == 7 && !mist) record("mist", mist = true);
        if (pl.coolant == 9) {
            if (flood) record("flood", flood = false);
            if (mist) record("mist", mist = false);
        }
        if (pl.aux >= 0) {
            int pin = static_cast<int>(*pl.p);
            bool on = pl.aux == 62 || pl.aux == 64;
            if (on != (aux_on.count(pin) > 0)) {
                if (on)
                    aux_on.insert(pin);
                else
                    aux_on.erase(pin);
                record(fmt::format("aux{}", pin), on);
            }
        }
        if (pl.distance >= 0) absolute = pl.distance == 90;
        if (pl.motion >= 0) motion_mode = pl.motion;
        if (moves) {
            Block b;
            b.target = planned;
            for (auto [axis, v] : pl.axes)
                b.target[axis] = pl.g53 ? v : absolute ? v + wco[axis] : planned[axis] + v;
            b.rapid = mode == 0;
            b.feed_deg_per_min = feed;
            b.queued = now;
            for (const auto& f : faults) {
                if (f.kind == GrblFault::Kind::Alarm) b.alarm_code = f.code;
                if (f.kind == GrblFault::Kind::LoseSteps) {
                    auto axis = letters.find(f.axis);
                    if (axis != std::string::npos) b.lose.emplace_back(axis, f.deg);
                }
            }
            planned = b.target;
            queue.push_back(std::move(b));
            update(now);
        } else {
            for (const auto& f : faults)
                if (f.kind == GrblFault::Kind::Alarm) {
                    raise_alarm(f.code, current_pos(now));
                    return Outcome::Done;
                }
        }
        if (pl.g4) {
            dwelling = true;
            dwell_until = now + std::chrono::duration_cast<Clock::duration>(
                                    std::chrono::duration<double>(*pl.p / K));
            return Outcome::Done;  // answered when the dwell ends
        }
        emit("ok");
        return Outcome::Done;
    }

    void error(int code) {
        if (opt.error_latch) latched = code;
        emit(fmt::format("error:{}", code));
    }

    void run_system(const std::string& s, const std::vector<GrblFault>& faults,
                    Clock::time_point now) {
        latched = 0;  // grblHAL: a '$' command clears the error latch
        bool idle_or_alarm = state == GrblState::Idle || state == GrblState::Alarm;
        if (s == "$") {
            emit("[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
        } else if (s == "$$") {
            for (auto [k, v] : settings) {
                if (k == 10 || k == 20 || k == 21 || k == 22 || k == 23 || (k >= 0 && k <= 6) ||
                    k == 13 || k == 26 || k == 32)
                    emit(fmt::format("${}={}", k, static_cast<int>(v)));
                else
                    emit(fmt::format("${}={:.3f}", k, v));
            }
        } else if (s == "$I") {
            emit("[VER:1.1f.20240101:btfkit simulator]");
            emit(fmt::format("[OPT:V,{},{}]", opt.planner_blocks, opt.rx_buffer_bytes));
            emit(fmt::format("[AXS:{}:{}]", n(), letters));
            if (opt.banner.starts_with("GrblHAL")) emit("[FIRMWARE:grblHAL]");
        } else if (s == "$G") {
            emit(fmt::format("[GC:G{} G54 G17 G21 G{} G94 M5 M{} T0 F{} S0]", motion_mode,
                             absolute ? 90 : 91, flood ? 8 : 9, feed));
        } else if (s == "$#") {
            emit("[G54:" + coords(wco) + "]");
        } else if (s == "$H") {
            if (settings.at(22) == 0) return error(5);
            if (!idle_or_alarm || motion_busy()) return error(8);
            state = GrblState::Idle;
            Block b;
            b.homing = true;
            b.queued = now;
            for (const auto& f : faults)
                if (f.kind == GrblFault::Kind::Alarm) b.alarm_code = f.code;
            queue.push_back(std::move(b));
            update(now);
            return;  // ok when the cycle completes
        } else if (s == "$X") {
            if (state == GrblState::Alarm) {
                state = GrblState::Idle;
                emit("[MSG:Caution: Unlocked]");
            }
        } else if (s.size() > 2 && s[1] >= '0' && s[1] <= '9' && s.find('=') != std::string::npos) {
            auto eq = s.find('=');
            char* end = nullptr;
            long k = std::strtol(s.c_str() + 1, &end, 10);
            if (end != s.c_str() + eq || !settings.count(static_cast<int>(k))) return error(3);
            std::string v = s.substr(eq + 1);
            double d = std::strtod(v.c_str(), &end);
            if (v.empty() || *end != '\0') return error(2);
            if (!idle_or_alarm) return error(8);
            settings[static_cast<int>(k)] = d;
        } else {
            return error(3);
        }
        emit("ok");
    }

    std::vector<GrblFault> faults_for(const std::string& clean) {
        std::vector<GrblFault> hit;
        for (size_t i = 0; i < opt.faults.size(); ++i) {
            const auto& f = opt.faults[i];
            bool match =
                f.line ? f.line == line_no
                       : clean.find(f.match) != std::string::npos && ++match_counts[i] == f.nth;
            if (match) hit.push_back(f);
        }
        return hit;
    }

    void on_line(const std::string& raw, Clock::time_point now) {
        std::string s = normalize(raw);
        if (s.empty()) {
            latched = 0;  // a blank line clears grblHAL's error latch
            emit("ok");
            return;
        }
        ++line_no;
        auto faults = faults_for(s);
        for (const auto& f : faults) {
            switch (f.kind) {
                case GrblFault::Kind::Drop:
                    drop_connection();
                    return;
                case GrblFault::Kind::Garbage:
                    raw_write("\x01\xfe#%\x7f\xc3garbage\x02\r\n");
                    break;
                case GrblFault::Kind::Error:
                    latched = opt.error_latch ? f.code : 0;
                    emit(fmt::format("error:{}", f.code));
                    return;
                case GrblFault::Kind::Stall:
                    stalled = capturing = true;
                    stall_until = now + std::chrono::duration_cast<Clock::duration>(
                                            std::chrono::duration<double>(f.seconds));
                    break;
                default:
                    break;
            }
        }
        execute(s, faults, now);
        capturing = false;
    }

    void execute(const std::string& s, const std::vector<GrblFault>& faults,
                 Clock::time_point now) {
        if (s[0] == '$') return run_system(s, faults, now);
        if (latched) return emit(fmt::format("error:{}", latched));
        if (run_gcode(s, faults, now) == Outcome::Wait) held.emplace(s, faults);
    }

    bool blocked() const {
        return critical || stalled || held.has_value() || dwelling || state == GrblState::Home;
    }

    void service(Clock::time_point now) {
        if (dwelling && now >= dwell_until) {
            dwelling = false;
            emit("ok");
        }
        if (stalled && now >= stall_until) {
            stalled = false;
            raw_write(stalled_output);
            stalled_output.clear();
        }
        if (held && !critical && !stalled) {
            auto [s, faults] = *held;
            held.reset();
            if (run_gcode(s, faults, now) == Outcome::Wait) held.emplace(s, faults);
        }
        while (!blocked()) {
            auto eol = rx.find_first_of("\r\n");
            if (eol == std::string::npos) break;
            std::string line = rx.substr(0, eol);
            rx.erase(0, eol + 1);
            on_line(line, now);
            update(now);
        }
    }

    void on_bytes(const char* data, size_t len, Clock::time_point now) {
        for (size_t i = 0; i < len; ++i) {
            unsigned char c = static_cast<unsigned char>(data[i]);
            if (c == '?') {
                if (!stalled) raw_write(status_report(now) + "\r\n");
            } else if (c == '!') {
                feed_hold(now);
            } else if (c == '~') {
                resume(now);
            } else if (c == 0x18) {
                soft_reset(now);
            } else if (c >= 0x80) {
                // Extended real-time commands (overrides, jog cancel): accepted, no effect.
            } else if (rx.size() < static_cast<size_t>(opt.rx_buffer_bytes)) {
                rx.push_back(static_cast<char>(c));
            }  // else: receive buffer overflow, the byte is lost as on a real UART
        }
    }

    Clock::time_point next_event(Clock::time_point now) const {
        auto next = now + std::chrono::milliseconds(50);
        if (seg) {
            next = std::min(next, real_time(*seg, seg->duration()));
            if (seg->alarm_at >= 0) next = std::min(next, real_time(*seg, seg->alarm_at));
        }
        if (dwelling) next = std::min(next, dwell_until);
        if (stalled) next = std::min(next, stall_until);
        return next;
    }

    void read_fd(int& fd, bool socket, Clock::time_point now) {
        char buf[512];
        for (;;) {
            ssize_t r =
                socket ? ::recv(fd, buf, sizeof buf, MSG_DONTWAIT) : ::read(fd, buf, sizeof buf);
            if (r > 0) {
                on_bytes(buf, static_cast<size_t>(r), now);
                continue;
            }
            if (r == 0 && socket) {  // the client went away
                ::close(fd);
                fd = -1;
            }
            return;
        }
    }

    void loop() {
        for (;;) {
            pollfd fds[4];
            int nfds = 0;
            Clock::time_point next;
            {
                std::lock_guard lock(m);
                if (stop) return;
                auto now = Clock::now();
                update(now);
                service(now);
                update(now);
                next = next_event(now);
                fds[nfds++] = {wake[0], POLLIN, 0};
                if (master >= 0) fds[nfds++] = {master, POLLIN, 0};
                if (listen_fd >= 0) fds[nfds++] = {listen_fd, POLLIN, 0};
                if (client_fd >= 0) fds[nfds++] = {client_fd, POLLIN, 0};
            }
            auto wait = std::max(next - Clock::now(), Clock::duration::zero());
            timespec ts{};
            ts.tv_sec = std::chrono::duration_cast<std::chrono::seconds>(wait).count();
            ts.tv_nsec = (std::chrono::duration_cast<std::chrono::nanoseconds>(wait) -
                          std::chrono::seconds(ts.tv_sec))
                             .count();
            int rc = ::ppoll(fds, nfds, &ts, nullptr);
            if (rc <= 0) continue;
            std::lock_guard lock(m);
            auto now = Clock::now();
            update(now);
            for (int i = 0; i < nfds; ++i) {
                if (!fds[i].revents) continue;
                int fd = fds[i].fd;
                if (fd == wake[0]) {
                    char c;
                    while (::read(wake[0], &c, 1) > 0) {
                    }
                } else if (fd == master) {
                    read_fd(master, false, now);
                } else if (fd == listen_fd) {
                    int c = ::accept4(listen_fd, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
                    if (c >= 0) {
                        if (client_fd >= 0) ::close(client_fd);  // one client at a time
                        client_fd = c;
                        rx.clear();
                        banner();
                    }
                } else if (fd == client_fd) {
                    read_fd(client_fd, true, now);
                }
            }
        }
    }
};

GrblSimulator::GrblSimulator(GrblSimulatorOptions options) : impl_(std::make_unique<Impl>()) {
    Impl& s = *impl_;
    if (!(options.time_scale > 0)) throw InputError("--time-scale", "must be > 0");
    if (options.axes.empty()) throw InputError("simulator", "needs at least one axis");
    if (!options.pty && !options.tcp) throw InputError("simulator", "serve a pty, TCP or both");
    size_t highest = 2;  // GRBL boards have at least X, Y and Z
    for (const auto& a : options.axes) {
        auto i = kAxisOrder.find(a.letter);
        if (i == std::string_view::npos)
            throw InputError("--axes",
                             fmt::format("'{}' is not a GRBL axis letter (XYZABC)", a.letter));
        highest = std::max(highest, i);
    }
    s.letters = std::string(kAxisOrder.substr(0, highest + 1));
    s.K = options.time_scale;
    s.settings = {{0, 10},
                  {1, 25},
                  {2, 0},
                  {3, 0},
                  {4, 0},
                  {5, 0},
                  {6, 0},
                  {10, options.report_wpos ? 0.0 : 1.0},
                  {11, 0.010},
                  {12, 0.002},
                  {13, 0},
                  {20, 0},
                  {21, 0},
                  {22, options.homing_enabled ? 1.0 : 0.0},
                  {23, 0},
                  {24, 100},
                  {25, options.homing_seek_deg_per_min},
                  {26, 250},
                  {27, options.homing_pulloff_deg},
                  {30, 1000},
                  {31, 0},
                  {32, 0}};
    SimulatedAxis fallback;
    s.phys_off.assign(s.n(), fallback.start_offset_deg);
    for (size_t i = 0; i < s.n(); ++i) {
        const SimulatedAxis* a = &fallback;
        for (const auto& c : options.axes)
            if (c.letter == s.letters[i]) a = &c;
        int k = static_cast<int>(i);
        s.settings[100 + k] = a->steps_per_deg;
        s.settings[110 + k] = a->max_rate_deg_per_min;
        s.settings[120 + k] = a->accel_deg_per_s2;
        s.settings[130 + k] = a->travel_deg;
        s.phys_off[i] = a->start_offset_deg;
    }
    s.pos.assign(s.n(), 0.0);
    s.planned = s.pos;
    s.wco = options.work_offset;
    s.wco.resize(s.n(), 0.0);
    s.match_counts.assign(options.faults.size(), 0);
    // Power-up with homing enabled: locked in Alarm until $H or $X, as GRBL's HOMING_INIT_LOCK.
    s.state = options.homing_enabled ? GrblState::Alarm : GrblState::Idle;
    s.opt = std::move(options);
    if (::pipe2(s.wake, O_NONBLOCK | O_CLOEXEC) != 0) throw Error("simulator: pipe failed");
    if (s.opt.pty) s.open_pty();
    if (s.opt.tcp) s.open_tcp();
    if (s.opt.pty) s.banner();
    s.thread = std::thread([&s] { s.loop(); });
}

GrblSimulator::~GrblSimulator() {
    Impl& s = *impl_;
    {
        std::lock_guard lock(s.m);
        s.stop = true;
    }
    char c = 1;
    ssize_t r = ::write(s.wake[1], &c, 1);
    (void)r;
    if (s.thread.joinable()) s.thread.join();
    s.close_pty();
    if (s.listen_fd >= 0) ::close(s.listen_fd);
    if (s.client_fd >= 0) ::close(s.client_fd);
    ::close(s.wake[0]);
    ::close(s.wake[1]);
    if (!s.opt.pty_link.empty()) {
        std::error_code ec;
        if (std::filesystem::is_symlink(std::filesystem::symlink_status(s.opt.pty_link)))
            std::filesystem::remove(s.opt.pty_link, ec);
    }
}

std::string GrblSimulator::pty_path() const {
    std::lock_guard lock(impl_->m);
    return impl_->opt.pty_link.empty() ? impl_->slave_path : impl_->opt.pty_link;
}

int GrblSimulator::tcp_port() const {
    return impl_->port;
}

std::string GrblSimulator::tcp_address() const {
    return fmt::format("tcp:127.0.0.1:{}", impl_->port);
}

std::string GrblSimulator::address() const {
    return impl_->opt.pty ? pty_path() : tcp_address();
}

std::vector<SimulatedOutputEvent> GrblSimulator::output_events() const {
    std::lock_guard lock(impl_->m);
    return impl_->events;
}

std::vector<double> GrblSimulator::machine_position() const {
    std::lock_guard lock(impl_->m);
    return impl_->current_pos(Clock::now());
}

GrblState GrblSimulator::state() const {
    std::lock_guard lock(impl_->m);
    return impl_->state;
}

long GrblSimulator::lines_received() const {
    std::lock_guard lock(impl_->m);
    return impl_->line_no;
}

int GrblSimulator::connections_dropped() const {
    std::lock_guard lock(impl_->m);
    return impl_->drops;
}

}  // namespace btf
