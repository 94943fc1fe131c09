// The capture runner on the arm4 rig through the simulated grblHAL board on a real
// pseudo-terminal, with the simulated camera rendering the directions the rig reached.
#include "acquisition/grbl_capture_rig.h"

#include <catch2/catch.hpp>

#include <thread>

#include "acquisition/capture_runner.h"
#include "acquisition/simulated_camera.h"
#include "dataset/dataset_inspect.h"
#include "dataset/test_support.h"
#include "rig/grbl_simulator.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

constexpr double kTimeScale = 40;

/// A board for the rig, served on a pty behind a stable symlink (a dropped connection
/// gets a new pty; the link follows it).
GrblSimulatorOptions board(const RigModel& rig, const std::string& tag,
                           std::vector<GrblFault> faults = {}) {
    GrblSimulatorOptions o = simulator_for_rig(rig, "main");
    o.time_scale = kTimeScale;
    o.pty_link = (fs::temp_directory_path() / ("btf-acq-" + tag + "-" + std::to_string(::getpid())))
                     .string();
    o.faults = std::move(faults);
    return o;
}

RigDriverOptions fast(const std::string& address) {
    RigDriverOptions o;
    o.addresses["main"] = address;
    o.timing.banner_wait = std::chrono::milliseconds(300);
    o.timing.reply_timeout = std::chrono::milliseconds(2000);
    o.timing.watchdog = std::chrono::milliseconds(1000);
    o.timing.poll = std::chrono::milliseconds(30);
    return o;
}

/// Views on the pole and a 30-degree ring, lights on a 50-degree ring: every pair reachable.
Sampling sampling() {
    return make_ring_sampling("grbl-test",
                              {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 3, Degrees(0)}},
                              {{Degrees(50), 3, Degrees(0)}});
}

/// The pairs in view-major order, each on its first inverse-kinematics branch.
std::vector<CaptureStep> steps(const RigModel& rig, const Sampling& s) {
    std::vector<CaptureStep> out;
    for (const auto& v : s.views)
        for (const auto& l : s.lights) {
            auto branches = inverse_kinematics(rig, {v.direction, l.direction});
            REQUIRE_FALSE(branches.empty());
            CaptureStep step;
            step.view = v.id;
            step.light = l.id;
            step.axes = branches.front();
            step.move_s = 2;
            out.push_back(step);
        }
    return out;
}

struct Run {
    Dataset dataset;
    CaptureReport report;
};

Run capture(const fs::path& dir, GrblSimulator& sim, const RigModel& rig, bool resume,
            std::vector<std::string>* log_lines, RunControl* control = nullptr) {
    Sampling s = sampling();
    SimulatedCamera camera("coins:seed=3", [] {
        RenderOptions r;
        r.size = 16;
        r.spp = 1;
        return r;
    }());
    Dataset base = make_dataset(dir, s, rig.name, camera.description(), 11, camera.width(),
                                camera.height(), 3);
    auto log = [&](const std::string& line) {
        if (log_lines) log_lines->push_back(line);
    };
    Dataset d = open_capture_dataset(std::move(base), resume, log);
    GrblCaptureRig grbl(rig, fast(sim.address()));
    RigConnection conn{&grbl, [&](const AxisPositions& p) { return forward_kinematics(rig, p); }};
    CaptureOptions o;
    o.quiet = true;
    o.keep_free_bytes = 0;
    o.rig_backoff_s = 0.05;
    o.settle_wait_s = rig.settle_s / kTimeScale;
    o.exposure_wait_s = rig.exposure_s / kTimeScale;
    o.log = log;
    o.control = control;
    CaptureReport r = run_capture(d, steps(rig, s), camera, &conn, o);
    return {d, r};
}

/// The log lines as one text, for Contains checks.
std::string joined(const std::vector<std::string>& lines) {
    std::string all;
    for (const auto& l : lines) all += l + "\n";
    return all;
}

}  // namespace

TEST_CASE("grbl capture: arm4 on a simulated board over a pty, triggers and reached angles") {
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig, "plain"));
    fs::path dir = test::fresh_dir("grbl_plain");
    Run r = capture(dir, sim, rig, false, nullptr);
    CHECK(r.report.captured == 12);
    CHECK(r.report.missing == 0);
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 12);
    // one coolant pulse (on + off) per sample
    CHECK(sim.output_events().size() == 24);
    for (const auto& e : d.entries) {
        INFO("view " << e.view << " light " << e.light);
        // the controller reports whole steps (1/80 degree): reached = requested to a step
        CHECK(e.view_achieved.angle_to(e.view_requested).degrees().value < 0.02);
        CHECK(e.light_achieved.angle_to(e.light_requested).degrees().value < 0.02);
    }
}

TEST_CASE("grbl capture: a dropped link is reconnected and re-homed — the data are the same") {
    RigModel rig = load_rig("arm4");
    fs::path ref_dir = test::fresh_dir("grbl_ref"), dir = test::fresh_dir("grbl_drop");
    {
        GrblSimulator sim(board(rig, "ref"));
        capture(ref_dir, sim, rig, false, nullptr);
    }
    GrblFault drop;
    drop.kind = GrblFault::Kind::Drop;
    drop.match = "G0";
    drop.nth = 5;
    GrblSimulator sim(board(rig, "drop", {drop}));
    std::vector<std::string> log;
    Run r = capture(dir, sim, rig, false, &log);
    CHECK(r.report.captured == 12);
    CHECK(sim.connections_dropped() == 1);
    std::string all = joined(log);
    CHECK_THAT(all, Catch::Contains("rig: moving: "));
    CHECK_THAT(all, Catch::Contains("then homing again before any move"));
    CHECK_THAT(all, Catch::Contains("rig: reconnected and homed; continuing"));
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref_dir));
}

TEST_CASE("grbl capture: a hard-limit alarm stops the run with words and a resume hint") {
    RigModel rig = load_rig("arm4");
    GrblFault alarm;
    alarm.kind = GrblFault::Kind::Alarm;
    alarm.code = 1;
    alarm.match = "G0";
    alarm.nth = 3;
    GrblSimulator sim(board(rig, "alarm", {alarm}));
    fs::path dir = test::fresh_dir("grbl_alarm");
    std::vector<std::string> log;
    CHECK_THROWS_WITH(capture(dir, sim, rig, false, &log),
                      Catch::Contains("ALARM:1") && Catch::Contains("needs a person at the rig") &&
                          Catch::Contains("resume with: btf capture --resume"));
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 2);

    // After the person has looked: a resume re-homes (clearing the alarm) and completes.
    GrblSimulator fixed(board(rig, "fixed"));
    Run r = capture(dir, fixed, rig, true, &log);
    CHECK(r.report.already == 2);
    CHECK(r.report.captured == 10);
}

TEST_CASE("grbl capture: a fault during the first homing is recovered like one during a move") {
    RigModel rig = load_rig("arm4");
    GrblFault drop;
    drop.kind = GrblFault::Kind::Drop;
    drop.match = "$H";
    GrblSimulator sim(board(rig, "homing-drop", {drop}));
    fs::path dir = test::fresh_dir("grbl_homing_drop");
    std::vector<std::string> log;
    Run r = capture(dir, sim, rig, false, &log);
    CHECK(r.report.captured == 12);
    CHECK(sim.connections_dropped() == 1);
    std::string all = joined(log);
    CHECK_THAT(all, Catch::Contains("homing before the first sample"));
    CHECK_THAT(all, Catch::Contains("rig: reconnected and homed; continuing"));
}

TEST_CASE("grbl capture: Ctrl-C twice during a move halts the rig and stops the run") {
    RigModel rig = load_rig("arm4");
    GrblSimulatorOptions o = board(rig, "abandon");
    o.time_scale = 2;  // slow enough to be caught moving
    GrblSimulator sim(o);
    fs::path dir = test::fresh_dir("grbl_abandon");
    RunControl control;
    std::vector<std::string> log;
    std::thread t([&] {
        // Homing, then the first move; abandon while the board runs.
        while (sim.state() != GrblState::Run || sim.lines_received() < 12)
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        control.stop = true;
        control.abandon = true;
    });
    Run r = capture(dir, sim, rig, false, &log, &control);
    t.join();
    CHECK(r.report.stopped);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    CHECK(sim.state() != GrblState::Run);
    std::string all = joined(log);
    CHECK_THAT(all, Catch::Contains("stopped by the operator") &&
                        Catch::Contains("feed hold and soft reset sent"));
}

TEST_CASE("grbl capture: a link lost at the camera trigger is recovered, the sample retaken") {
    RigModel rig = load_rig("arm4");
    GrblFault drop;
    drop.kind = GrblFault::Kind::Drop;
    drop.match = "M8";
    drop.nth = 2;
    GrblSimulator sim(board(rig, "trigger-drop", {drop}));
    fs::path dir = test::fresh_dir("grbl_trigger_drop");
    std::vector<std::string> log;
    Run r = capture(dir, sim, rig, false, &log);
    CHECK(r.report.captured == 12);
    CHECK(sim.connections_dropped() == 1);
    std::string all = joined(log);
    CHECK_THAT(all, Catch::Contains("triggering the camera"));
    CHECK_THAT(all, Catch::Contains("rig: reconnected and homed; continuing"));
    // every sample got its own trigger pulse after the recovery: 12 on + 12 off, plus the
    // pulse that was cut off by the drop (its M8 never arrived)
    CHECK(sim.output_events().size() >= 24);
}

namespace {

GrblFault fault(GrblFault::Kind kind, const std::string& match, int nth = 1, int code = 0) {
    GrblFault f;
    f.kind = kind;
    f.match = match;
    f.nth = nth;
    f.code = code ? code : 20;  // error:20, unsupported command
    if (kind == GrblFault::Kind::Stall) f.seconds = 3600;
    return f;
}

}  // namespace

TEST_CASE("grbl capture: faults on homing, settings and the trigger are recovered by one policy") {
    using K = GrblFault::Kind;
    RigModel rig = load_rig("arm4");
    fs::path ref_dir = test::fresh_dir("grbl_policy_ref"), dir = test::fresh_dir("grbl_policy");
    {
        GrblSimulator sim(board(rig, "policy-ref"));
        capture(ref_dir, sim, rig, false, nullptr);
    }
    // ALARM:6 cuts off the first homing cycle; the reconnect's $$ is rejected; the homing
    // after that is rejected too; a trigger (M8) stalls; a trigger's M9 is rejected; a
    // later M8 drops the link.
    GrblSimulator sim(
        board(rig, "policy",
              {fault(K::Alarm, "$H", 1, 6), fault(K::Error, "$$", 2), fault(K::Error, "$H", 3),
               fault(K::Stall, "M8", 3), fault(K::Error, "M9", 6), fault(K::Drop, "M8", 9)}));
    std::vector<std::string> log;
    Run r = capture(dir, sim, rig, false, &log);
    std::string all = joined(log);
    INFO(all);
    CHECK(r.report.captured == 12);
    CHECK(sim.connections_dropped() == 1);
    CHECK_THAT(all,
               Catch::Contains("ALARM:6") && Catch::Contains("homing before the first sample"));
    CHECK_THAT(all, Catch::Contains("'$$' rejected"));
    CHECK_THAT(all, Catch::Contains("'$H' rejected"));
    CHECK_THAT(all, Catch::Contains("no reply to 'M8'"));
    CHECK_THAT(all, Catch::Contains("'M9' rejected"));
    CHECK_THAT(all, Catch::Contains("triggering the camera: main: connection lost"));
    CHECK_THAT(all, Catch::Contains("rig: reconnected and homed; continuing"));
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref_dir));
}

TEST_CASE("grbl capture: a trigger line rejected again after the reconnect stops with the hint") {
    using K = GrblFault::Kind;
    RigModel rig = load_rig("arm4");
    GrblSimulator sim(board(rig, "rejected", {fault(K::Error, "M8", 4), fault(K::Error, "M8", 5)}));
    fs::path dir = test::fresh_dir("grbl_rejected");
    std::vector<std::string> log;
    CHECK_THROWS_WITH(capture(dir, sim, rig, false, &log),
                      Catch::Contains("'M8' rejected") &&
                          Catch::Contains("(again after a reconnect)") &&
                          Catch::Contains("needs a person at the rig") &&
                          Catch::Contains("resume with: btf capture --resume " + dir.string()));
    CHECK(read_dataset(dir).count(SampleStatus::Captured) == 3);

    GrblSimulator fixed(board(rig, "rejected-fixed"));
    Run r = capture(dir, fixed, rig, true, &log);
    CHECK(r.report.already == 3);
    CHECK(r.report.captured == 9);
    VerifyOptions vo;
    vo.quiet = true;
    CHECK(verify_dataset(read_dataset(dir), vo).complete());
}

TEST_CASE("grbl capture: a homing cycle failed at the switches stops with the hint") {
    using K = GrblFault::Kind;
    RigModel rig = load_rig("arm4");
    // The link drops at the 5th move; the homing of the recovery fails (ALARM:9).
    GrblSimulator sim(
        board(rig, "homing-fail", {fault(K::Drop, "G0", 5), fault(K::Alarm, "$H", 2, 9)}));
    fs::path dir = test::fresh_dir("grbl_homing_fail");
    std::vector<std::string> log;
    CHECK_THROWS_WITH(capture(dir, sim, rig, false, &log),
                      Catch::Contains("ALARM:9") && Catch::Contains("needs a person at the rig") &&
                          Catch::Contains("resume with: btf capture --resume " + dir.string()));
    CHECK(read_dataset(dir).count(SampleStatus::Captured) == 4);
}
