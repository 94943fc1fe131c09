// bench_grbl: the GRBL link against the simulated controller. Prints medians of
//  1. status round trip ('?' → report) over a pty and over loopback TCP;
//  2. streaming short G1 lines: send-and-wait (baseline) vs character counting, lines/s;
//  3. timing fidelity: measured / modelled duration of a coordinated move sequence.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <vector>

#include "core/clock.h"
#include "rig/grbl_controller.h"
#include "rig/grbl_simulator.h"
#include "rig/grbl_streamer.h"
#include "rig/motion.h"
#include "rig/rig_driver.h"
#include "rig/transport.h"

using namespace btf;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

GrblSimulatorOptions board(bool tcp, double time_scale) {
    GrblSimulatorOptions o = simulator_for_rig(load_rig("arm4"), "main");
    o.homing_enabled = false;
    o.time_scale = time_scale;
    o.pty = !tcp;
    o.tcp = tcp;
    return o;
}

double status_round_trip_us(bool tcp) {
    GrblSimulator sim(board(tcp, 1));
    auto link = open_transport(sim.address(), 115200);
    GrblStreamer s(*link, {"bench", StreamMode::SendAndWait, 128, 2000ms});
    link->discard_input();
    s.expect_banner(true);  // the TCP side greets each new client with a banner
    s.command("");
    s.expect_banner(false);
    std::vector<double> t;
    for (int i = 0; i < 300; ++i) {
        long n = s.status_count();
        auto start = Clock::now();
        s.realtime('?');
        s.pump(Clock::now() + 2s, [&] { return s.status_count() > n; });
        t.push_back(seconds_since(start) * 1e6);
    }
    return median(t);
}

double stream_lines_per_s(StreamMode mode) {
    GrblSimulator sim(board(false, 1e6));  // motion is instantaneous: the link is the limit
    auto link = open_transport(sim.address(), 115200);
    GrblStreamer s(*link, {"bench", mode, 128, 2000ms});
    link->discard_input();
    s.command("");
    std::vector<std::string> lines;
    for (int i = 0; i < 400; ++i)
        lines.push_back(fmt::format("G1 X{:.3f} Y{:.3f} F3000", (i % 50) * 1.5, (i % 7) * 2.0));
    auto start = Clock::now();
    s.stream(lines);
    return static_cast<double>(lines.size()) / seconds_since(start);
}

double timing_ratio(bool tcp) {
    const double K = 10;
    GrblSimulatorOptions o = board(tcp, K);
    GrblSimulator sim(o);
    RigDriverOptions ro;
    ro.addresses["main"] = sim.address();
    GrblControllerConfig c = controller_configs(load_rig("arm4"), ro).at(0);
    c.timing.banner_wait = 200ms;
    c.trust_position = true;
    GrblController ctl(c);
    ctl.connect();
    std::vector<AxisDynamics> dyn;
    for (const auto& a : c.axes) dyn.push_back({a.max_rate_deg_per_min / 60, a.accel_deg_per_s2});
    const std::vector<std::array<double, 4>> seq = {
        {180, 30, 90, 45}, {-90, 75, 300, 10}, {0, 0, 0, 0}, {270, 60, 200, 80}, {-30, 15, 20, 30}};
    std::array<double, 4> at{};
    double model = 0;
    auto start = Clock::now();
    for (const auto& t : seq) {
        std::vector<double> d{t[0] - at[0], t[1] - at[1], t[2] - at[2], t[3] - at[3]};
        double e = coordinated_move_time(d, dyn);
        model += e / K;
        ctl.start_move({{'X', t[0]}, {'Y', t[1]}, {'Z', t[2]}, {'A', t[3]}});
        ctl.wait_motion(e);
        at = t;
    }
    return seconds_since(start) / model;
}

}  // namespace

int main() {
    std::vector<double> pty, tcp, saw, cc, fid_pty, fid_tcp;
    for (int rep = 0; rep < 3; ++rep) {
        pty.push_back(status_round_trip_us(false));
        tcp.push_back(status_round_trip_us(true));
        saw.push_back(stream_lines_per_s(StreamMode::SendAndWait));
        cc.push_back(stream_lines_per_s(StreamMode::CharacterCounting));
        fid_pty.push_back(timing_ratio(false));
        fid_tcp.push_back(timing_ratio(true));
    }
    fmt::print(
        "status round trip (median of 3 x 300): pty {:.0f} us, tcp {:.0f} us "
        "(tcp/pty {:.2f})\n",
        median(pty), median(tcp), median(tcp) / median(pty));
    fmt::print(
        "streaming 400 G1 lines over a pty (median of 3): send-and-wait {:.0f} lines/s "
        "(baseline), character counting {:.0f} lines/s, ratio {:.2f}x\n",
        median(saw), median(cc), median(cc) / median(saw));
    fmt::print(
        "move sequence, measured / modelled duration at 10x (median of 3): pty {:.4f}, "
        "tcp {:.4f}\n",
        median(fid_pty), median(fid_tcp));
    return 0;
}
