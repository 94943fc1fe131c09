#include "rig/rig_driver.h"

#include <catch2/catch.hpp>
#include <chrono>

#include "rig/grbl_simulator.h"
#include "rig/grbl_test_rig.h"

using namespace btf;
using namespace btf::test;
using Clock = std::chrono::steady_clock;

namespace {

RigDriverOptions fast_options() {
    RigDriverOptions o;
    o.timing = arm4_controller("").timing;
    return o;
}

}  // namespace

TEST_CASE("controller overrides must name a controller of the rig") {
    RigModel rig = load_rig("arm4");
    RigDriverOptions o;
    o.addresses["side"] = "/dev/ttyUSB1";
    CHECK_THROWS_WITH(controller_configs(rig, o),
                      Catch::Contains("rig 'arm4' has no controller 'side' (known: main)"));
    o.addresses = {{"main", "tcp:127.0.0.1:5"}};
    auto configs = controller_configs(rig, o);
    REQUIRE(configs.size() == 1);
    CHECK(configs[0].address == "tcp:127.0.0.1:5");
    CHECK(configs[0].trigger == TriggerKind::Coolant);
    REQUIRE(configs[0].axes.size() == 4);
    CHECK(configs[0].axes[3].name == "light_tilt");
    CHECK(configs[0].axes[3].letter == 'A');
    CHECK(configs[0].axes[0].min_deg == -360);
}

TEST_CASE("the built-in arm4 rig against its simulated board: home, move, trigger") {
    RigModel rig = load_rig("arm4");
    GrblSimulatorOptions so = simulator_for_rig(rig, "main");
    so.time_scale = kTimeScale;
    GrblSimulator sim(so);
    RigDriverOptions o = fast_options();
    o.addresses["main"] = sim.address();
    RigDriver driver(rig, o);
    driver.connect();
    CHECK_FALSE(driver.positions_trusted());
    driver.home();
    CHECK(driver.positions_trusted());
    AxisPositions target;
    target[Axis::Turntable] = -120;
    target[Axis::CameraTilt] = 45;
    target[Axis::LightAzimuth] = 200;
    target[Axis::LightTilt] = 60;
    auto from = driver.position();
    auto start = Clock::now();
    driver.move_to(target);
    double measured = std::chrono::duration<double>(Clock::now() - start).count();
    double model = move_time(rig, from, target) / kTimeScale;
    CHECK(measured >= model * 0.99);
    CHECK(measured <= model * 1.03 + kLinkSlack_s);
    auto p = driver.position();
    for (Axis a : kAllAxes) CHECK(p[a] == Approx(target[a]).margin(1e-3));
    driver.trigger();
    CHECK(sim.output_events().size() == 2);
}

TEST_CASE("a rig spread over two boards (pty and TCP): a move goes to both and waits for all") {
    RigModel rig = load_rig("arm4");
    rig.controllers.push_back(rig.controllers[0]);
    rig.controllers[1].name = "arm";
    rig.controllers[1].trigger = TriggerKind::None;
    rig.axis(Axis::LightAzimuth).controller = "arm";
    rig.axis(Axis::LightAzimuth).letter = 'X';
    rig.axis(Axis::LightTilt).controller = "arm";
    rig.axis(Axis::LightTilt).letter = 'Y';
    GrblSimulatorOptions a = simulator_for_rig(rig, "main");
    a.time_scale = kTimeScale;
    GrblSimulatorOptions b = simulator_for_rig(rig, "arm");
    b.time_scale = kTimeScale;
    b.pty = false;
    b.tcp = true;
    GrblSimulator sim_a(a), sim_b(b);
    RigDriverOptions o = fast_options();
    o.addresses = {{"main", sim_a.address()}, {"arm", sim_b.address()}};
    RigDriver driver(rig, o);
    REQUIRE(driver.controllers().size() == 2);
    driver.connect();
    driver.home();

    // Homed toward every minimum: each axis a pull-off (1 deg) above it.
    AxisPositions from = driver.position();
    CHECK(from[Axis::Turntable] == Approx(-359).margin(1e-3));
    CHECK(from[Axis::LightTilt] == Approx(1).margin(1e-3));
    AxisPositions target;
    target[Axis::Turntable] = 90;  // main: 449 deg at 60 deg/s
    target[Axis::CameraTilt] = 10;
    target[Axis::LightAzimuth] = 300;  // arm: 299 deg at 40 deg/s
    target[Axis::LightTilt] = 70;
    auto start = Clock::now();
    driver.move_to(target);
    double measured = std::chrono::duration<double>(Clock::now() - start).count();
    auto d = rig.dynamics();
    std::vector<double> main_delta{90 + 359, 10 - 1}, arm_delta{300 - 1, 70 - 1};
    std::vector<AxisDynamics> main_dyn{d[0], d[1]}, arm_dyn{d[2], d[3]};
    double slowest = std::max(coordinated_move_time(main_delta, main_dyn),
                              coordinated_move_time(arm_delta, arm_dyn)) /
                     kTimeScale;
    CHECK(measured >= slowest * 0.99);
    CHECK(measured <= slowest * 1.03 + kLinkSlack_s);
    // GRBL machine coordinates: rig angle - max, inside [-travel, 0].
    CHECK(sim_b.machine_position()[0] == Approx(300 - 360).margin(1e-3));
    CHECK(sim_a.machine_position()[0] == Approx(90 - 360).margin(1e-3));
    auto p = driver.position();
    CHECK(p[Axis::LightTilt] == Approx(70).margin(1e-3));
    driver.trigger();  // only main has a trigger
    CHECK(sim_a.output_events().size() == 2);
    CHECK(sim_b.output_events().empty());
}

TEST_CASE("rig recovery as the capture runner does it: reconnect and home after faults") {
    RigModel rig = load_rig("arm4");
    GrblSimulatorOptions so = simulator_for_rig(rig, "main");
    so.time_scale = kTimeScale;
    so.pty_link = temp_link("rig-recover");
    so.faults = parse_fault_spec("alarm:match=G53,nth=1,code=1; drop:match=G53,nth=3");
    GrblSimulator sim(so);
    RigDriverOptions o = fast_options();
    o.addresses["main"] = sim.address();
    RigDriver driver(rig, o);
    driver.home();  // connects on demand
    CHECK_THAT(driver.description(), Catch::StartsWith("main: grblHAL 1.1f at " + so.pty_link));
    AxisPositions a;
    a[Axis::Turntable] = 90;
    a[Axis::CameraTilt] = 30;
    CHECK_THROWS_AS(driver.move_to(a), GrblAlarmError);
    CHECK_FALSE(driver.positions_trusted());
    driver.home();  // resets the hard-limit lock, homes
    driver.move_to(a);
    AxisPositions b = a;
    b[Axis::LightTilt] = 40;
    CHECK_THROWS_AS(driver.move_to(b), GrblLinkError);  // the board dropped the link
    driver.reconnect();
    // Idle with homing enabled after the reconnect: homed since power-up (GRBL's lock).
    CHECK(driver.positions_trusted());
    driver.home();
    driver.move_to(b);
    CHECK(driver.position()[Axis::LightTilt] == Approx(40).margin(1e-3));
}
