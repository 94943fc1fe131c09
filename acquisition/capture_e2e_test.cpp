// End-to-end: the real `btf capture` program, killed with SIGKILL at seeded points and
// resumed, must end with the same bytes as an uninterrupted run; SIGINT stops it cleanly.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include <chrono>
#include <fstream>
#include <map>
#include <random>
#include <thread>

#include "core/atomic_file.h"
#include "dataset/dataset_inspect.h"
#include "dataset/test_support.h"
#include "rig/grbl_simulator.h"
#include "rig/schedule.h"
#include "tests/btf_command.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
    return test::spawn_btf(args, log, true);
}

int wait_for(pid_t pid) {
    return test::wait_for_exit(pid);
}

/// Runs btf to the end; its output is in `log` (appended).
int run_btf(const std::vector<std::string>& args, const fs::path& log) {
    return wait_for(spawn(args, log));
}

size_t journal_lines(const fs::path& dir) {
    return test::journal_lines(dir);
}

/// Runs until the capture is set up and its journal has `lines` complete lines (plus
/// `extra_us`), then SIGKILLs.
/// Returns false if the run finished first.
bool kill_at(const std::vector<std::string>& args, const fs::path& dir, size_t lines, int extra_us,
             const fs::path& log) {
    pid_t pid = spawn(args, log);
    for (;;) {
        int status;
        if (::waitpid(pid, &status, WNOHANG) == pid) return false;
        if (fs::exists(dir / "capture.yaml") && journal_lines(dir) >= lines) break;
        std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    std::this_thread::sleep_for(std::chrono::microseconds(extra_us));
    ::kill(pid, SIGKILL);
    wait_for(pid);
    return true;
}

fs::path small_sampling_file(const fs::path& dir) {
    fs::path p = dir / "small.yaml";
    write_file_atomically(p,
                          "name: small\n"
                          "views: [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 4}, "
                          "{theta_deg: 60, count: 4}]\n"
                          "lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 4}]\n");
    return p;
}

std::vector<std::string> render_args(const fs::path& sampling, const fs::path& out) {
    return {"-q",     "capture", "--no-rig", "--sampling", sampling.string(), "--out", out.string(),
            "--size", "32",      "--spp",    "2",          "--seed",          "7"};
}

/// A planned arm4 schedule for 5 views x 5 lights (the pole pair is excluded: camera and
/// light would coincide).
fs::path small_schedule(const fs::path& dir) {
    Sampling s =
        make_ring_sampling("e2e-rig", {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(0)}},
                           {{Degrees(0), 1, Degrees(0)}, {Degrees(50), 4, Degrees(45)}});
    Schedule sch = plan_schedule(load_rig("arm4"), s);
    fs::path p = dir / "schedule.yaml";
    write_schedule(p, sch);
    return p;
}

std::vector<std::string> rig_args(const fs::path& schedule, const fs::path& out) {
    return {"-q",           "capture", schedule.string(), "--out", out.string(), "--simulate-rig",
            "--time-scale", "50",      "--size",          "16",    "--spp",      "1",
            "--seed",       "3"};
}

}  // namespace

TEST_CASE("e2e: rig capture on the simulated board (pty) killed with SIGKILL and resumed") {
    fs::path root = test::fresh_dir("e2e_rig");
    fs::path schedule = small_schedule(root);
    fs::path ref = root / "ref", dir = root / "killed", log = root / "log.txt";
    REQUIRE(run_btf(rig_args(schedule, ref), log) == 0);
    Dataset r = read_dataset(ref);
    CHECK(r.count(SampleStatus::Captured) == 24);
    CHECK(r.count(SampleStatus::Excluded) == 1);
    CHECK_THAT(r.find(0, 0)->reason, Catch::Contains("apart"));
    CHECK(r.rig_name == "arm4");

    std::mt19937 rng(7);
    std::vector<size_t> points;
    for (int i = 0; i < 3; ++i) points.push_back(std::uniform_int_distribution<size_t>(0, 23)(rng));
    std::sort(points.begin(), points.end());
    std::vector<std::string> resume = {"-q", "capture", "--resume", dir.string()};
    int kills = 0;
    for (size_t k = 0; k < points.size(); ++k) {
        int extra_us = std::uniform_int_distribution<int>(0, 20000)(rng);
        INFO("kill point " << points[k] << " + " << extra_us << " us");
        kills += kill_at(k == 0 ? rig_args(schedule, dir) : resume, dir, points[k], extra_us, log);
    }
    CHECK(kills >= 2);
    REQUIRE(run_btf(resume, log) == 0);
    CHECK(read_dataset(dir).count(SampleStatus::Captured) == 24);
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref));
}

TEST_CASE("e2e: rig capture with controller faults and camera failures completes") {
    fs::path root = test::fresh_dir("e2e_faults");
    fs::path schedule = small_schedule(root);
    fs::path dir = root / "ds", log = root / "log.txt";
    // A camera that fails the first attempt at steps 2 and 7 (a marker file per step).
    fs::path frame = root / "frame.png";
    write_png8(frame, 4, 4, 3, std::vector<uint8_t>(48, 90));
    write_file_atomically(root / "cam.sh",
                          "#!/bin/sh\n"
                          "step=$1; out=$2; mark=\"$(dirname \"$0\")/failed-$step\"\n"
                          "if { [ $step = 2 ] || [ $step = 7 ]; } && [ ! -e \"$mark\" ]; then\n"
                          "  touch \"$mark\"; echo 'camera busy' >&2; exit 1\n"
                          "fi\n"
                          "cp \"$(dirname \"$0\")/frame.png\" \"$out\"\n");
    std::vector<std::string> args = rig_args(schedule, dir);
    args.erase(args.begin());  // not quiet: the problems are reported on stderr
    std::vector<std::string> extra = {"--camera",
                                      "command",
                                      "--camera-ext",
                                      "png",
                                      "--camera-command",
                                      "sh " + (root / "cam.sh").string() + " {step} {path}",
                                      "--rig-fault",
                                      "drop:match=G0,nth=5; alarm:match=G0,nth=11,code=3; "
                                      "lose-steps:match=G0,nth=16,axis=X,deg=2"};
    args.insert(args.end(), extra.begin(), extra.end());
    REQUIRE(run_btf(args, log) == 0);
    std::string said = test::read_bytes(log);
    INFO(said);
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 24);
    CHECK_THAT(said,
               Catch::Contains("camera failed (attempt 1/3)") && Catch::Contains("camera busy"));
    CHECK_THAT(said, Catch::Contains("rig: reconnected and homed; continuing"));
    CHECK_THAT(said, Catch::Contains("ALARM:3"));
    CHECK_THAT(said, Catch::Contains("stopped at"));  // the lost steps, found and re-homed
    VerifyOptions vo;
    vo.quiet = true;
    CHECK(verify_dataset(d, vo).complete());
}

TEST_CASE("e2e: render-only capture killed with SIGKILL and resumed is bit-identical") {
    fs::path root = test::fresh_dir("e2e_kill");
    fs::path sampling = small_sampling_file(root);
    fs::path ref = root / "ref", dir = root / "killed", log = root / "log.txt";
    REQUIRE(run_btf(render_args(sampling, ref), log) == 0);
    REQUIRE(read_dataset(ref).count(SampleStatus::Captured) == 45);

    // Kill points: journal line counts from a seeded generator, increasing, plus a kill
    // before the first sample is recorded.
    std::mt19937 rng(20261215);
    std::vector<size_t> points = {0};
    for (int i = 0; i < 4; ++i) points.push_back(std::uniform_int_distribution<size_t>(1, 44)(rng));
    std::sort(points.begin(), points.end());
    int kills = 0;
    std::vector<std::string> resume = {"-q", "capture", "--resume", dir.string()};
    for (size_t k = 0; k < points.size(); ++k) {
        int extra_us = std::uniform_int_distribution<int>(0, 3000)(rng);
        INFO("kill point " << points[k] << " + " << extra_us << " us");
        kills +=
            kill_at(k == 0 ? render_args(sampling, dir) : resume, dir, points[k], extra_us, log);
    }
    CHECK(kills >= 3);
    REQUIRE(run_btf(resume, log) == 0);
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 45);
    VerifyOptions vo;
    vo.quiet = true;
    VerifyReport v = verify_dataset(d, vo);
    CHECK(v.complete());
    CHECK(v.stray_files.empty());
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref));
}

TEST_CASE("e2e: SIGINT stops cleanly with a resume hint — the resumed run completes") {
    fs::path root = test::fresh_dir("e2e_sigint");
    fs::path sampling = small_sampling_file(root);
    fs::path dir = root / "ds", log = root / "log.txt";
    // A slow command camera (0.05 s per picture) so the signal lands mid-run.
    fs::path frame = root / "frame.png";
    write_png8(frame, 4, 4, 3, std::vector<uint8_t>(48, 100));
    std::string cmd = "sleep 0.05; cp " + frame.string() + " {path}";
    std::vector<std::string> args = {
        "capture",      "--no-rig", "--sampling", sampling.string(),  "--out",
        dir.string(),   "--camera", "command",    "--camera-command", cmd,
        "--camera-ext", "png"};
    pid_t pid = spawn(args, log);
    while (journal_lines(dir) < 3) std::this_thread::sleep_for(std::chrono::milliseconds(5));
    ::kill(pid, SIGINT);
    int rc = wait_for(pid);
    CHECK(rc == 130);
    std::string said = test::read_bytes(log);
    CHECK_THAT(said, Catch::Contains("stopping after the current sample"));
    CHECK_THAT(said, Catch::Contains("resume with: btf capture --resume " + dir.string()));
    Dataset part = read_dataset(dir);
    size_t done = part.count(SampleStatus::Captured);
    CHECK(done >= 3);
    CHECK(done < 45);
    CHECK(done == journal_lines(dir));  // the manifest was written on the way out
    CHECK(part.width == 4);

    REQUIRE(run_btf({"-q", "capture", "--resume", dir.string()}, log) == 0);
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 45);
    Image img = load_sample_image(d, d.entries.back());
    CHECK(img.at(0, 0, 0) == Approx(std::pow((100 / 255.0 + 0.055) / 1.055, 2.4)).epsilon(1e-3));
}

TEST_CASE("e2e: capture input errors exit 2 with one line naming the option or file") {
    fs::path root = test::fresh_dir("e2e_errors");
    fs::path log = root / "log.txt";
    CHECK(run_btf({"capture", "--no-rig", "--sampling", "nope-42", "--out", (root / "a").string()},
                  log) == 2);
    CHECK(run_btf({"capture", "--no-rig", "--sampling", "bonn-81", "--out", (root / "b").string(),
                   "--surface", "coins:radius=-1"},
                  log) == 2);
    CHECK(run_btf({"capture", "--resume", (root / "none").string()}, log) == 2);
    std::string said = test::read_bytes(log);
    CHECK_THAT(said, Catch::Contains("btf: error: sampling 'nope-42'"));
    CHECK_THAT(said, Catch::Contains("btf: error: ") && Catch::Contains("radius"));
    CHECK_THAT(said, Catch::Contains("no capture.yaml"));
    CHECK_FALSE(fs::exists(root / "a"));  // nothing written for a bad start
}

TEST_CASE(
    "e2e: resume on a renumbered port with --controller, and a start that never began leaves "
    "nothing") {
    fs::path root = test::fresh_dir("e2e_readdress");
    // arm4 with short settle and exposure: the boards below run 50x faster, the waits do not.
    RigModel rig = load_rig("arm4");
    rig.settle_s = 0.01;
    rig.exposure_s = 0.01;
    Sampling s = make_ring_sampling("e2e-readdress", {{Degrees(30), 3, Degrees(0)}},
                                    {{Degrees(50), 4, Degrees(45)}});
    fs::path schedule = root / "schedule.yaml";
    write_schedule(schedule, plan_schedule(rig, s));
    fs::path dir = root / "ds", log = root / "log.txt";
    auto board = [&](const std::string& link) {
        GrblSimulatorOptions o = simulator_for_rig(rig, "main");
        o.time_scale = 50;
        o.pty_link = (root / link).string();
        return o;
    };
    auto args = [&](std::vector<std::string> a, const std::string& link) {
        a.insert(a.end(),
                 {"--controller", "main=" + (root / link).string(), "--connect-wait", "0.2"});
        return a;
    };
    {
        GrblSimulator usb0(board("ttyUSB0"));
        pid_t pid = spawn(args({"-q", "capture", schedule.string(), "--out", dir.string(), "--size",
                                "16", "--spp", "1"},
                               "ttyUSB0"),
                          log);
        while (journal_lines(dir) < 3) std::this_thread::sleep_for(std::chrono::milliseconds(5));
        ::kill(pid, SIGINT);
        CHECK(wait_for(pid) == 130);
    }
    // After a power cut the adapter comes back as another port.
    GrblSimulator usb1(board("ttyUSB1"));
    REQUIRE(run_btf(args({"-q", "capture", "--resume", dir.string()}, "ttyUSB1"), log) == 0);
    Dataset d = read_dataset(dir);
    CHECK(d.count(SampleStatus::Captured) == 12);
    CHECK_THAT(test::read_bytes(dir / "capture.yaml"), Catch::Contains("ttyUSB1"));
    CHECK_THAT(test::read_bytes(log), Catch::Contains("controller 'main': now at"));

    // A port that is not there: exit 2 naming the controller, and no folder left behind.
    fs::path never = root / "never";
    CHECK(run_btf({"capture", schedule.string(), "--out", never.string(), "--controller",
                   "main=/dev/ttyUSB-nope", "--connect-wait", "0.2"},
                  log) == 2);
    std::string said = test::read_bytes(log);
    CHECK_THAT(said, Catch::Contains("controller 'main'") && Catch::Contains("btf rig ports"));
    CHECK_THAT(said, Catch::Contains("nothing was captured, so the folder was removed"));
    CHECK_FALSE(fs::exists(never));
}
