#include "rig/grbl_controller.h"

#include <fcntl.h>
#include <stdlib.h>
#include <unistd.h>
#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "rig/grbl_simulator.h"
#include "rig/grbl_test_rig.h"
#include "rig/motion.h"

using namespace btf;
using namespace btf::test;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

std::vector<AxisDynamics> dynamics(const GrblControllerConfig& c) {
    std::vector<AxisDynamics> d;
    for (const auto& a : c.axes) d.push_back({a.max_rate_deg_per_min / 60.0, a.accel_deg_per_s2});
    return d;
}

// Drives a sequence of moves and returns {measured seconds, model seconds / time scale}.
std::pair<double, double> timed_moves(GrblController& ctl,
                                      const std::vector<std::array<double, 4>>& targets) {
    auto dyn = dynamics(ctl.config());
    std::array<double, 4> at{};
    auto p = ctl.position();
    at = {p['X'], p['Y'], p['Z'], p['A']};
    double model = 0;
    auto start = Clock::now();
    for (const auto& t : targets) {
        std::vector<double> delta{t[0] - at[0], t[1] - at[1], t[2] - at[2], t[3] - at[3]};
        double expected = coordinated_move_time(delta, dyn);
        model += expected / kTimeScale;
        ctl.start_move({{'X', t[0]}, {'Y', t[1]}, {'Z', t[2]}, {'A', t[3]}});
        ctl.wait_motion(expected);
        at = t;
    }
    return {since(start), model};
}

const std::vector<std::array<double, 4>> kSequence = {
    {180, 30, 90, 45}, {-90, 75, 300, 10}, {0, 0, 0, 0}, {270, 60, 200, 80}, {-30, 15, 20, 30}};

}  // namespace

TEST_CASE("controller over a real pty: connect, homing, timed moves match the model, triggers") {
    GrblSimulator sim(arm4_board());
    GrblControllerConfig cfg = arm4_controller(sim.address());
    cfg.trigger = TriggerKind::Coolant;
    cfg.trigger_pulse_s = 0.2;
    GrblController ctl(cfg);
    ctl.connect();
    CHECK(ctl.banner());
    CHECK(ctl.banner()->grblhal());
    CHECK(ctl.settings().at(110) == "3600.000");
    CHECK(ctl.check_settings().empty());
    CHECK(ctl.rx_buffer_bytes() == 1024);  // grblHAL's [OPT:VNML+,100,1024,...]
    // Power-up with homing enabled is an Alarm lock; nothing moves before homing.
    CHECK(ctl.state() == ControllerState::Alarm);
    CHECK_FALSE(ctl.positions_trusted());
    CHECK_THROWS_WITH(ctl.start_move({{'X', 10}}), Catch::Contains("home"));
    // $X leaves the Alarm lock but proves nothing about where the axes are.
    ctl.unlock();
    CHECK(ctl.state() == ControllerState::Idle);
    CHECK_FALSE(ctl.positions_trusted());
    CHECK_THROWS_WITH(ctl.start_move({{'X', 10}}), Catch::Contains("not trusted"));

    ctl.home();
    CHECK(ctl.state() == ControllerState::Idle);
    CHECK(ctl.positions_trusted());
    // GRBL's machine space: homed toward min, each axis stops a pull-off (1 deg) inside.
    auto p = ctl.position();
    CHECK(p['X'] == Approx(-359).margin(1e-3));
    CHECK(p['A'] == Approx(1).margin(1e-3));
    CHECK(sim.machine_position()[0] == Approx(-720 + 1).margin(1e-3));
    CHECK(sim.machine_position()[3] == Approx(-85 + 1).margin(1e-3));

    auto [measured, model] = timed_moves(ctl, kSequence);
    INFO("measured " << measured << " s, model " << model << " s");
    CHECK(measured >= model * 0.99);
    CHECK(measured <= model * 1.03 + kLinkSlack_s * kSequence.size());
    p = ctl.position();
    CHECK(p['X'] == Approx(-30).margin(1e-3));
    CHECK(p['Y'] == Approx(15).margin(1e-3));
    CHECK(p['Z'] == Approx(20).margin(1e-3));
    CHECK(p['A'] == Approx(30).margin(1e-3));
    // Rig -30 deg of [-360, 360] is machine -30 - 360: every target inside [-travel, 0].
    CHECK(sim.machine_position()[0] == Approx(-390).margin(1e-3));
    CHECK(sim.machine_position()[1] == Approx(15 - 80).margin(1e-3));

    // Out-of-range targets never reach the wire.
    CHECK_THROWS_WITH(ctl.start_move({{'Y', 81}}), Catch::Contains("outside the rig's range"));

    // Camera trigger on flood coolant: one pulse of trigger_pulse_s (time-scaled dwell).
    ctl.trigger();
    auto ev = sim.output_events();
    REQUIRE(ev.size() == 2);
    CHECK(ev[0].output == "flood");
    CHECK(ev[0].on);
    CHECK_FALSE(ev[1].on);
    CHECK(ev[1].time_s - ev[0].time_s >= 0.2 / kTimeScale * 0.9);
    CHECK(ctl.state() == ControllerState::Idle);
}

TEST_CASE("controller over loopback TCP: WPos+WCO reports, character counting, aux trigger") {
    GrblSimulatorOptions o = arm4_board(false, true);
    o.report_wpos = true;
    o.work_offset = {10, 0, -5, 0};
    GrblSimulator sim(o);
    CHECK(sim.address().starts_with("tcp:127.0.0.1:"));
    GrblControllerConfig cfg = arm4_controller(sim.address());
    cfg.mode = StreamMode::CharacterCounting;
    cfg.trigger = TriggerKind::Aux;
    cfg.trigger_pin = 2;
    GrblController ctl(cfg);
    ctl.connect();
    ctl.home();
    auto [measured, model] = timed_moves(ctl, kSequence);
    INFO("measured " << measured << " s, model " << model << " s");
    CHECK(measured >= model * 0.99);
    CHECK(measured <= model * 1.03 + kLinkSlack_s * kSequence.size());
    // Machine positions come out right although the board reports work positions.
    auto p = ctl.position();
    CHECK(p['X'] == Approx(-30).margin(1e-3));
    CHECK(p['Z'] == Approx(20).margin(1e-3));
    ctl.trigger();
    auto ev = sim.output_events();
    REQUIRE(ev.size() == 2);
    CHECK(ev[0].output == "aux2");
    CHECK(ev[0].on);
    CHECK_FALSE(ev[1].on);
}

TEST_CASE("controller refuses a board whose settings differ from the rig, unless told") {
    GrblSimulatorOptions o = arm4_board();
    o.axes[0].steps_per_deg = 100;
    o.axes[3].accel_deg_per_s2 = 20;
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    CHECK_THROWS_WITH(ctl.connect(),
                      Catch::Contains("$100=100 but the rig has steps per degree 80") &&
                          Catch::Contains("$123=20 but the rig has acceleration") &&
                          Catch::Contains("--ignore-settings"));
    CHECK(ctl.state() == ControllerState::Disconnected);
    GrblControllerConfig lax = arm4_controller(sim.address());
    lax.ignore_settings_mismatch = true;
    GrblController ctl2(lax);
    ctl2.connect();
    CHECK(ctl2.check_settings().size() == 2);

    // A 3-axis board lacks $103..$133 for the light tilt on A.
    GrblSimulatorOptions three = arm4_board();
    three.axes.pop_back();
    GrblSimulator sim3(three);
    GrblController ctl3(arm4_controller(sim3.address()));
    CHECK_THROWS_WITH(ctl3.connect(),
                      Catch::Contains("$103 (steps per degree for axis 'light_tilt' (A)) "
                                      "not reported"));
}

TEST_CASE("injected error:N stops with the line and its meaning, then the latch is cleared") {
    GrblSimulatorOptions o = arm4_board();
    o.faults = parse_fault_spec("error:match=G53,nth=2,code=20");
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    ctl.home();
    ctl.start_move({{'X', 10}});
    ctl.wait_motion(1);
    try {
        ctl.start_move({{'X', 20}});
        FAIL("no error");
    } catch (const GrblCommandError& e) {
        CHECK(e.code() == 20);
        CHECK(e.line() == "G90 G53 G0 X-340.000");  // rig 20 deg: machine 20 - 360
        CHECK_THAT(e.what(), Catch::Contains("'G90 G53 G0 X-340.000' rejected: error:20 "
                                             "(Unsupported command"));
    }
    // grblHAL would repeat error:20 for every line until the blank line the driver sent.
    ctl.start_move({{'X', 30}});
    ctl.wait_motion(1);
    CHECK(ctl.position()['X'] == Approx(30).margin(1e-3));
}

TEST_CASE("ALARM mid-move: explained stop, positions distrusted, recovery by reset and homing") {
    GrblSimulatorOptions o = arm4_board();
    o.faults = parse_fault_spec("alarm:match=G53,code=1");
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    ctl.home();
    ctl.start_move({{'X', 300}});
    CHECK_THROWS_WITH(ctl.wait_motion(6), Catch::Contains("ALARM:1 (Hard limit triggered") &&
                                              Catch::Contains("while running 'G4 P0'"));
    CHECK(ctl.state() == ControllerState::Alarm);
    CHECK_FALSE(ctl.positions_trusted());
    double x = sim.machine_position()[0] + 360;  // in rig degrees, halfway from -359 to 300
    CHECK(x > -300);
    CHECK(x < 250);
    // Hard limits need a reset ("Reset to continue"), then homing.
    ctl.soft_reset();
    CHECK(ctl.state() == ControllerState::Alarm);
    ctl.home();
    ctl.start_move({{'X', 40}});
    ctl.wait_motion(2);
    CHECK(ctl.position()['X'] == Approx(40).margin(1e-3));
}

TEST_CASE("dropped connection: hang-up reported, reconnect through the pty link, re-home") {
    GrblSimulatorOptions o = arm4_board();
    o.pty_link = temp_link("drop");
    o.faults = parse_fault_spec("drop:match=G53,nth=2");
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    ctl.home();
    ctl.start_move({{'Y', 20}});
    ctl.wait_motion(2);
    CHECK_THROWS_WITH(ctl.start_move({{'Y', 30}}), Catch::Contains("connection lost"));
    CHECK(ctl.state() == ControllerState::Disconnected);
    CHECK(sim.connections_dropped() == 1);
    ctl.connect();  // the link now points at the new pty
    // With homing enabled GRBL stays locked in Alarm from power-up until homed: a board
    // found Idle has been homed and still knows where it is (a reset would have locked it).
    CHECK(ctl.state() == ControllerState::Idle);
    CHECK(ctl.positions_trusted());
    ctl.start_move({{'Y', 30}});
    ctl.wait_motion(2);
    CHECK(ctl.position()['Y'] == Approx(30).margin(1e-3));
}

TEST_CASE("garbage bytes on the line are skipped — stalled replies hit the timeout/watchdog") {
    SECTION("garbage") {
        GrblSimulatorOptions o = arm4_board();
        o.faults = parse_fault_spec("garbage:match=G53; garbage:line=1");
        GrblSimulator sim(o);
        GrblController ctl(arm4_controller(sim.address()));
        ctl.connect();
        ctl.home();
        ctl.start_move({{'Z', 90}});
        ctl.wait_motion(3);
        CHECK(ctl.position()['Z'] == Approx(90).margin(1e-3));
    }
    SECTION("stalled reply to a command") {
        GrblSimulatorOptions o = arm4_board();
        o.faults = parse_fault_spec("stall:match=G53,seconds=60");
        GrblSimulator sim(o);
        GrblControllerConfig cfg = arm4_controller(sim.address());
        cfg.timing.reply_timeout = 400ms;
        GrblController ctl(cfg);
        ctl.connect();
        ctl.home();
        auto start = Clock::now();
        CHECK_THROWS_WITH(ctl.start_move({{'Z', 90}}),
                          Catch::Contains("no reply to 'G90 G53 G0 Z-270.000' within 0.4 s"));
        CHECK(since(start) < 1.5);
        CHECK(ctl.state() == ControllerState::Disconnected);
    }
    SECTION("controller goes silent while moving") {
        GrblSimulatorOptions o = arm4_board();
        o.faults = parse_fault_spec("stall:match=G4,seconds=60");
        GrblSimulator sim(o);
        GrblController ctl(arm4_controller(sim.address()));
        ctl.connect();
        ctl.home();
        ctl.start_move({{'Z', 90}});
        auto start = Clock::now();
        CHECK_THROWS_WITH(ctl.wait_motion(3), Catch::Contains("stopped answering"));
        CHECK(since(start) < 3);
    }
}

TEST_CASE("lost steps are caught by the position check after the move") {
    GrblSimulatorOptions o = arm4_board();
    o.faults = parse_fault_spec("lose-steps:match=G53,axis=X,deg=0.5");
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    ctl.home();
    ctl.start_move({{'X', 45}});
    CHECK_THROWS_WITH(
        ctl.wait_motion(2),
        Catch::Contains("axis 'turntable' (X) stopped at 45.500") && Catch::Contains("re-home"));
    CHECK_FALSE(ctl.positions_trusted());
}

TEST_CASE("feed hold stops the motion, resume finishes it — soft reset mid-move is ALARM:3") {
    GrblSimulator sim(arm4_board());
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    ctl.home();
    ctl.start_move({{'X', 360}});  // 6.7 s at 60 deg/s, /20
    std::this_thread::sleep_for(80ms);
    ctl.feed_hold();
    std::this_thread::sleep_for(100ms);  // deceleration (<= 0.67 s / 20) is over
    double x1 = ctl.position()['X'];
    CHECK(ctl.state() == ControllerState::Hold);
    std::this_thread::sleep_for(60ms);
    CHECK(ctl.position()['X'] == Approx(x1).margin(1e-6));
    CHECK(x1 > -350);
    CHECK(x1 < 350);
    ctl.resume();
    ctl.wait_motion(8);
    CHECK(ctl.position()['X'] == Approx(360).margin(1e-3));

    ctl.start_move({{'X', 0}});
    std::this_thread::sleep_for(50ms);
    ctl.soft_reset();
    CHECK(ctl.state() == ControllerState::Alarm);
    CHECK_FALSE(ctl.positions_trusted());
}

TEST_CASE("no controller, homing disabled: clear errors, no hang") {
    SECTION("a pty nobody answers on") {
        int master = posix_openpt(O_RDWR | O_NOCTTY);
        REQUIRE(master >= 0);
        grantpt(master);
        unlockpt(master);
        GrblControllerConfig cfg = arm4_controller(ptsname(master));
        cfg.timing.reply_timeout = 500ms;
        GrblController ctl(cfg);
        auto start = Clock::now();
        CHECK_THROWS_WITH(ctl.connect(), Catch::Contains("no GRBL controller answers"));
        CHECK(since(start) < 2);
        CHECK(ctl.state() == ControllerState::Disconnected);
        ::close(master);
    }
    SECTION("homing disabled ($22=0)") {
        GrblSimulatorOptions o = arm4_board();
        o.homing_enabled = false;
        GrblSimulator sim(o);
        GrblControllerConfig cfg = arm4_controller(sim.address());
        CHECK_THROWS_WITH(GrblController(cfg).connect(),
                          Catch::Contains("$22=0 but the rig has homing enabled"));
        cfg.ignore_settings_mismatch = true;
        GrblController ctl(cfg);
        ctl.connect();
        CHECK(ctl.state() == ControllerState::Idle);
        CHECK_FALSE(ctl.positions_trusted());
        CHECK_THROWS_WITH(ctl.home(), Catch::Contains("'$H' rejected: error:5 (Setting disabled"));
    }
}

TEST_CASE("plain GRBL 1.1 flavour over TCP: banner on connect, no error latch") {
    GrblSimulatorOptions o = arm4_board(false, true);
    o.flavor = GrblFlavor::Grbl11;
    o.faults = parse_fault_spec("error:match=G53,code=33");
    GrblSimulator sim(o);
    GrblController ctl(arm4_controller(sim.address()));
    ctl.connect();
    REQUIRE(ctl.banner());
    CHECK(ctl.banner()->firmware == "Grbl");
    CHECK(ctl.banner()->version == "1.1h");
    CHECK_FALSE(ctl.banner()->grblhal());
    ctl.home();
    CHECK_THROWS_WITH(ctl.start_move({{'X', 5}}),
                      Catch::Contains("error:33 (Invalid gcode ID:33: motion command target is "
                                      "invalid)"));
    ctl.start_move({{'X', 5}});
    ctl.wait_motion(1);
    CHECK(ctl.position()['X'] == Approx(5).margin(1e-3));
}
