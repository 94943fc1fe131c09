// The operator's commands (goto, jog, unlock, configure, watch, console) and the driver's safe
// stops, against the simulated board over a real pty, with homing and soft limits on and
// homing toward either end of the axes.
#include "rig/rig_operations.h"

#include <unistd.h>

#include <atomic>
#include <catch2/catch.hpp>
#include <chrono>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "rig/grbl_simulator.h"
#include "rig/grbl_test_rig.h"
#include "rig/rig_console.h"

using namespace btf;
using namespace btf::test;
using namespace std::chrono_literals;

namespace {

/// arm4 with every home switch at `end` ("min" or "max").
RigModel arm4_homing_to(const std::string& end) {
    std::string yaml(builtin_rig_yaml("arm4"));
    for (size_t at = 0; (at = yaml.find("home: min", at)) != std::string::npos; at += 6)
        yaml.replace(at, 9, "home: " + end);
    return rig_from_yaml(YAML::Load(yaml), "arm4-" + end, "");
}

GrblSimulatorOptions board(const RigModel& rig) {
    GrblSimulatorOptions o = simulator_for_rig(rig, "main");
    o.time_scale = kTimeScale;
    return o;
}

RigDriverOptions fast(const std::string& address) {
    RigDriverOptions o;
    o.addresses["main"] = address;
    o.timing.banner_wait = 300ms;
    o.timing.reply_timeout = 2000ms;
    o.timing.watchdog = 1000ms;
    o.timing.poll = 30ms;
    return o;
}

}  // namespace

TEST_CASE("rig: home, goto and jog with soft limits on, homing toward either end") {
    for (std::string end : {"min", "max"}) {
        INFO("home: " << end);
        RigModel rig = arm4_homing_to(end);
        GrblSimulator sim(board(rig));
        RigDriver driver(rig, fast(sim.address()));
        driver.connect();
        CHECK(driver.controllers()[0]->check_settings().empty());  // $20=1, $23 as the rig
        CHECK_FALSE(driver.positions_trusted());                   // power-up Alarm lock
        driver.home();
        CHECK(driver.positions_trusted());
        AxisPositions p = driver.position();
        for (Axis a : kAllAxes) {
            const AxisSpec& s = rig.axis(a);
            // The switch at that end; the axis backs off by the pull-off (1 deg).
            CHECK(p[a] == Approx(end == "min" ? s.min_deg + 1 : s.max_deg - 1).margin(1e-3));
        }
        // Machine coordinates always inside [-travel, 0].
        for (double m : sim.machine_position()) CHECK(m <= 1e-9);

        GotoReport g = rig_goto(driver, {Direction::from_spherical(Degrees(30), Degrees(0)),
                                         Direction::from_spherical(Degrees(45), Degrees(90))});
        CHECK(g.view_error_deg < 0.02);
        CHECK(g.light_error_deg < 0.02);
        for (double m : sim.machine_position()) CHECK(m <= 1e-9);
        double tilt = driver.position()[Axis::CameraTilt];
        CHECK(tilt == Approx(30).margin(0.02));

        std::string jogged = rig_jog(driver, Axis::CameraTilt, 5);
        CHECK_THAT(jogged, Catch::Contains("jogged camera_tilt +5.000 deg"));
        CHECK(driver.position()[Axis::CameraTilt] == Approx(tilt + 5).margin(0.02));
        long lines = sim.lines_received();
        CHECK_THROWS_WITH(rig_jog(driver, Axis::CameraTilt, 60),
                          Catch::Contains("outside its range [0, 80]"));
        CHECK(sim.lines_received() == lines);  // refused before anything was sent
    }
}

TEST_CASE("rig: goto and jog refuse camera and light closer than the minimum separation") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriver driver(rig, fast(sim.address()));
    driver.connect();
    driver.home();
    long lines = sim.lines_received();
    Direction d = Direction::from_spherical(Degrees(45), Degrees(10));
    CHECK_THROWS_WITH(rig_goto(driver, {d, d}),
                      Catch::Contains("refusing") && Catch::Contains("minimum separation of 6"));
    CHECK_THROWS_WITH(rig_goto(driver, {d, Direction::from_spherical(Degrees(48), Degrees(10))}),
                      Catch::Contains("3.00 deg apart"));
    CHECK(sim.lines_received() <= lines + 1);  // at most a status; no motion line
    // Camera at 30 deg, light at 40 deg on the same azimuth: a 10 deg jog of the light
    // down would meet the camera.
    rig_goto(driver, {Direction::from_spherical(Degrees(30), Degrees(0)),
                      Direction::from_spherical(Degrees(40), Degrees(0))});
    CHECK_THROWS_WITH(rig_jog(driver, Axis::LightTilt, -8),
                      Catch::Contains("refusing") && Catch::Contains("minimum separation"));
}

TEST_CASE("rig: a move that overruns its time is stopped by feed hold and soft reset") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriverOptions o = fast(sim.address());
    o.timing.motion_timeout_factor = 0.05;  // any real move now overruns
    o.timing.motion_timeout_extra_s = 0;
    RigDriver driver(rig, o);
    driver.connect();
    driver.home();
    AxisPositions far = driver.position();
    far[Axis::Turntable] = 300;  // 659 deg: 11 s at 60 deg/s, 1.1 s at the time scale
    CHECK_THROWS_WITH(driver.move_to(far), Catch::Contains("did not finish") &&
                                               Catch::Contains("feed hold and soft reset sent"));
    // Nothing keeps moving: the board is stopped, short of the target.
    std::this_thread::sleep_for(100ms);
    double x = sim.machine_position()[0];
    CHECK(sim.state() != GrblState::Run);
    std::this_thread::sleep_for(200ms);
    CHECK(sim.machine_position()[0] == Approx(x).margin(1e-9));
    CHECK(x + 360 < 299);
    CHECK_FALSE(driver.positions_trusted());
}

TEST_CASE("rig: the operator aborts a move (Ctrl-C twice): the rig halts at once") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriver driver(rig, fast(sim.address()));
    driver.connect();
    driver.home();
    std::atomic<bool> abort{false};
    driver.set_operator({[&] { return abort.load(); }, nullptr, nullptr});
    AxisPositions far = driver.position();
    far[Axis::Turntable] = 300;
    std::thread t([&] {
        std::this_thread::sleep_for(150ms);
        abort = true;
    });
    auto start = std::chrono::steady_clock::now();
    CHECK_THROWS_WITH(driver.move_to(far), Catch::Contains("stopped by the operator") &&
                                               Catch::Contains("feed hold and soft reset"));
    t.join();
    CHECK(std::chrono::steady_clock::now() - start < 800ms);
    CHECK(sim.state() != GrblState::Run);
}

TEST_CASE("rig: unlock explains the power-up lock, and status points to configure") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriver driver(rig, fast(sim.address()));
    driver.connect();
    std::string text = rig_unlock(driver);
    CHECK_THAT(text, Catch::Contains("locked since power-up") && Catch::Contains("unlocked ($X") &&
                         Catch::Contains("not trusted: home before capturing"));
    CHECK(driver.controllers()[0]->state() == ControllerState::Idle);
    CHECK_THAT(rig_unlock(driver), Catch::Contains("not in Alarm"));
}

TEST_CASE("rig: configure shows the differences and writes the rig file's settings") {
    RigModel rig = load_rig("arm4");
    GrblSimulatorOptions o = board(rig);
    o.axes[1].max_rate_deg_per_min = 900;  // $111 off
    o.settings[23] = 0;                    // homing toward max: every switch at the wrong end
    GrblSimulator sim(o);
    RigDriverOptions ro = fast(sim.address());
    ro.ignore_settings_mismatch = true;
    RigDriver driver(rig, ro);
    CHECK_THAT(rig_status(driver), Catch::Contains("settings mismatch: $111=900") &&
                                       Catch::Contains("btf rig configure"));
    std::vector<ConfigurePlan> plans = plan_configure(driver);
    REQUIRE(plans.size() == 1);
    CHECK(plans[0].mismatches.size() == 2);
    CHECK(plans[0].lines == std::vector<std::string>{"$23=15", "$111=1200"});
    CHECK_THAT(plans[0].describe(), Catch::Contains("would write: $23=15 $111=1200"));
    CHECK_THAT(apply_configure(driver, plans),
               Catch::Contains("match the rig file") && Catch::Contains("btf rig home"));
    CHECK(driver.controllers()[0]->check_settings().empty());
    // A fresh connection sees the written values.
    RigDriver again(rig, fast(sim.address()));
    again.connect();
    CHECK(again.controllers()[0]->check_settings().empty());
}

TEST_CASE("rig: watch lines and the console, over a real pty") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriver driver(rig, fast(sim.address()));
    driver.connect();
    driver.home();
    std::string line = watch_line(driver);
    CHECK_THAT(line, Catch::Contains("main Idle") && Catch::Contains("turntable -359.000") &&
                         Catch::Contains("light_tilt    1.000"));

    int in[2];
    REQUIRE(::pipe(in) == 0);
    std::string script = "?\n$I\nG4 P0.01\nG5 X1\nhistory\n";
    REQUIRE(::write(in[1], script.data(), script.size()) == ssize_t(script.size()));
    ::close(in[1]);
    char* buf = nullptr;
    size_t len = 0;
    std::FILE* out = ::open_memstream(&buf, &len);
    int sent = run_console(*driver.controllers()[0], in[0], out);
    std::fclose(out);
    std::string text(buf, len);
    std::free(buf);
    ::close(in[0]);
    INFO(text);
    CHECK(sent == 4);
    CHECK_THAT(text, Catch::Contains("connected to main"));
    CHECK_THAT(text, Catch::Contains("<Idle|"));                 // the status report
    CHECK_THAT(text, Catch::Contains("[VER:"));                  // $I
    CHECK_THAT(text, Catch::Contains("error:20 (Unsupported"));  // G5: in words
    CHECK_THAT(text, Catch::Contains("   3  G4 P0.01"));         // history
}

TEST_CASE("rig: a feed hold from the machine pauses the move until cycle start, no re-homing") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig));
    RigDriverOptions o = fast(sim.address());
    o.timing.motion_timeout_factor = 1.2;  // the pause must not count against the move
    o.timing.motion_timeout_extra_s = 0.3;
    RigDriver driver(rig, o);
    driver.connect();
    driver.home();
    std::vector<std::string> said;
    std::atomic<bool> go{false};
    driver.set_operator(
        {nullptr, [&](const std::string& m) { said.push_back(m); }, [&] { return go.load(); }});
    AxisPositions far = driver.position();
    far[Axis::Turntable] = 300;  // 1.1 s at the time scale
    std::thread pendant([&] {
        std::this_thread::sleep_for(300ms);
        sim.press_feed_hold();
        std::this_thread::sleep_for(1500ms);  // longer than the whole move's time limit
        go = true;                            // the operator presses Enter: btf sends cycle start
    });
    auto start = std::chrono::steady_clock::now();
    driver.move_to(far);  // completes: no timeout, no fault
    pendant.join();
    CHECK(std::chrono::steady_clock::now() - start > 1500ms);
    CHECK(driver.positions_trusted());
    CHECK(driver.position()[Axis::Turntable] == Approx(300).margin(1e-3));
    REQUIRE(said.size() >= 3);
    CHECK_THAT(said[0], Catch::Contains("feed hold or door from the machine"));
    CHECK_THAT(said[1], Catch::Contains("cycle start sent"));
    CHECK_THAT(said.back(), Catch::Contains("running again"));

    // Cycle start pressed on the machine itself works the same, without the operator hook.
    driver.set_operator({nullptr, nullptr, nullptr});
    far[Axis::Turntable] = -300;
    std::thread button([&] {
        std::this_thread::sleep_for(300ms);
        sim.press_feed_hold();
        std::this_thread::sleep_for(400ms);
        sim.press_cycle_start();
    });
    driver.move_to(far);
    button.join();
    CHECK(driver.position()[Axis::Turntable] == Approx(-300).margin(1e-3));
}
