// End-to-end: the real `btf capture` program on a simulated grblHAL board (a real pty) with
// faults injected into homing, the settings read-out and the camera trigger: the run recovers
// by the one recovery policy, or stops with the command that resumes it, and the resumed
// dataset verifies. And the disk under it failing: an inode-starved or read-only tmpfs (when
// this process may mount one) stops the run with the first cause, never a masking manifest
// error, and leaves nothing that disagrees with the journal.
#include <fcntl.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <chrono>
#include <fstream>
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
    return test::spawn_btf(args, log, false);
}

int wait_for(pid_t pid) {
    return test::wait_for_exit(pid);
}

/// Runs btf to the end; its output is in `log` (overwritten).
int run_btf(const std::vector<std::string>& args, const fs::path& log) {
    return wait_for(spawn(args, log));
}

size_t journal_lines(const fs::path& dir) {
    return test::journal_lines(dir);
}

/// arm4 with short settle and exposure (the board runs 50x faster, the waits would not), on
/// 5 views x 5 lights: 24 steps (the pole pair is excluded).
RigModel quick_rig() {
    RigModel rig = load_rig("arm4");
    rig.settle_s = 0.01;
    rig.exposure_s = 0.01;
    return rig;
}

fs::path write_quick_schedule(const fs::path& dir) {
    Sampling s = make_ring_sampling("e2e-faults",
                                    {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(0)}},
                                    {{Degrees(0), 1, Degrees(0)}, {Degrees(50), 4, Degrees(45)}});
    fs::path p = dir / "schedule.yaml";
    write_schedule(p, plan_schedule(quick_rig(), s));
    return p;
}

/// A simulated grblHAL board behind `link` (a symlink that follows it across drops).
GrblSimulatorOptions board(const fs::path& link, const std::string& faults = "") {
    GrblSimulatorOptions o = simulator_for_rig(quick_rig(), "main");
    o.time_scale = 50;
    o.pty_link = link.string();
    o.faults = parse_fault_spec(faults);
    return o;
}

std::vector<std::string> link_args(const fs::path& link) {
    return {"--controller", "main=" + link.string(), "--connect-wait",
            "0.2",          "--reply-timeout",       "2"};
}

std::vector<std::string> start_args(const fs::path& schedule, const fs::path& out,
                                    const fs::path& link) {
    std::vector<std::string> a = {"capture", schedule.string(), "--out", out.string(), "--size",
                                  "16",      "--spp",           "1",     "--seed",     "3"};
    for (auto& s : link_args(link)) a.push_back(s);
    return a;
}

std::vector<std::string> resume_args(const fs::path& out, const fs::path& link) {
    std::vector<std::string> a = {"-q", "capture", "--resume", out.string()};
    for (auto& s : link_args(link)) a.push_back(s);
    return a;
}

/// `btf dataset verify DIR`: its exit status and output.
std::pair<int, std::string> verify(const fs::path& dir, const fs::path& log) {
    int rc = run_btf({"-q", "dataset", "verify", dir.string()}, log);
    return {rc, test::read_bytes(log)};
}

/// A tmpfs mounted at a folder for one test (when this process may mount: root in a
/// container or on a CI runner), unmounted at the end.
class Tmpfs {
  public:
    Tmpfs(fs::path dir, const std::string& options) : dir_(std::move(dir)) {
        ::umount2(dir_.c_str(), MNT_DETACH);  // left over by a killed earlier run
        fs::create_directories(dir_);
        mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, options.c_str()) == 0;
    }
    ~Tmpfs() {
        if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
    }
    bool mounted() const { return mounted_; }
    bool remount(const std::string& options, bool read_only) {
        unsigned long flags = MS_REMOUNT | (read_only ? MS_RDONLY : 0);
        return ::mount("tmpfs", dir_.c_str(), "tmpfs", flags, options.c_str()) == 0;
    }

  private:
    fs::path dir_;
    bool mounted_ = false;
};

}  // namespace

TEST_CASE("e2e: faults on homing, settings and the trigger are recovered with the same data") {
    fs::path root = test::fresh_dir("e2e_policy");
    fs::path schedule = write_quick_schedule(root);
    fs::path ref = root / "ref", dir = root / "ds", log = root / "log.txt";
    {
        GrblSimulator sim(board(root / "ref-board"));
        REQUIRE(run_btf(start_args(schedule, ref, root / "ref-board"), log) == 0);
    }
    // ALARM:6 cuts off the first homing; the reconnect's $$ is rejected; a trigger stalls;
    // an M9 is rejected; an M8 drops the link.
    GrblSimulator sim(board(root / "board",
                            "alarm:match=$H,code=6; error:match=$$,nth=2; "
                            "stall:match=M8,nth=3; error:match=M9,nth=6; drop:match=M8,nth=9"));
    int rc = run_btf(start_args(schedule, dir, root / "board"), log);
    std::string said = test::read_bytes(log);
    INFO(said);
    REQUIRE(rc == 0);
    CHECK_THAT(said, Catch::Contains("ALARM:6") && Catch::Contains("'$$' rejected") &&
                         Catch::Contains("no reply to 'M8'") && Catch::Contains("'M9' rejected") &&
                         Catch::Contains("triggering the camera: main: connection lost"));
    CHECK_THAT(said, Catch::Contains("rig: reconnected and homed; continuing"));
    CHECK(sim.connections_dropped() == 1);
    auto [vrc, vsaid] = verify(dir, log);
    CHECK(vrc == 0);
    CHECK_THAT(vsaid, Catch::Contains("intact and complete"));
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref));
}

TEST_CASE("e2e: a trigger rejected twice, a homing failed at the switches: stop, resume, verify") {
    fs::path root = test::fresh_dir("e2e_policy_stop");
    fs::path schedule = write_quick_schedule(root);
    fs::path dir = root / "ds", log = root / "log.txt";
    {
        // The 20th trigger is rejected, and again after the reconnect.
        GrblSimulator sim(board(root / "board", "error:match=M8,nth=20; error:match=M8,nth=21"));
        int rc = run_btf(start_args(schedule, dir, root / "board"), log);
        std::string said = test::read_bytes(log);
        INFO(said);
        CHECK(rc == 1);
        CHECK_THAT(said, Catch::Contains("btf: error: rig: triggering the camera") &&
                             Catch::Contains("'M8' rejected") &&
                             Catch::Contains("(again after a reconnect)") &&
                             Catch::Contains("resume with: btf capture --resume " + dir.string()));
        CHECK(journal_lines(dir) == 19);
    }
    {
        // Resumed: the link drops at the 2nd move, and the homing after the reconnect fails
        // at a limit switch (ALARM:9): a person has to look.
        GrblSimulator sim(
            board(root / "board", "drop:match=G0,nth=2; alarm:match=$H,nth=2,code=9"));
        int rc = run_btf(resume_args(dir, root / "board"), log);
        std::string said = test::read_bytes(log);
        INFO(said);
        CHECK(rc == 1);
        CHECK_THAT(said, Catch::Contains("ALARM:9") &&
                             Catch::Contains("needs a person at the rig") &&
                             Catch::Contains("resume with: btf capture --resume " + dir.string()));
        CHECK(journal_lines(dir) == 20);
    }
    GrblSimulator fixed(board(root / "board"));
    REQUIRE(run_btf(resume_args(dir, root / "board"), log) == 0);
    auto [vrc, vsaid] = verify(dir, log);
    CHECK(vrc == 0);
    CHECK_THAT(vsaid, Catch::Contains("24 captured files checked, 0 bad") &&
                          Catch::Contains("intact and complete"));
}

TEST_CASE("e2e: inodes run out mid-capture: the image write is the error, the journal wins") {
    fs::path root = test::fresh_dir("e2e_inodes");
    fs::path schedule = write_quick_schedule(root);
    fs::path ref = root / "ref", log = root / "log.txt";
    // Enough inodes for the folder, its files and about ten images.
    Tmpfs disk(root / "disk", "size=100m,nr_inodes=20");
    if (!disk.mounted()) {
        WARN("cannot mount a tmpfs here (not root?): the inode test is skipped");
        return;
    }
    fs::path dir = root / "disk" / "ds";
    {
        GrblSimulator sim(board(root / "ref-board"));
        REQUIRE(run_btf(start_args(schedule, ref, root / "ref-board"), log) == 0);
    }
    GrblSimulator sim(board(root / "board"));
    int rc = run_btf(start_args(schedule, dir, root / "board"), log);
    std::string said = test::read_bytes(log);
    INFO(said);
    CHECK(rc == 1);
    CHECK_THAT(said, Catch::Contains("the image could not be written") &&
                         Catch::Contains("no free inodes") &&
                         Catch::Contains("resume with: btf capture --resume " + dir.string()));
    // The emergency manifest write failed too: said, but never in place of the first cause.
    CHECK_THAT(said, Catch::Contains("btf: error: view "));
    CHECK_THAT(said, !Catch::Contains("btf: error: " + (dir / "dataset.yaml").string()));
    size_t journaled = journal_lines(dir);
    CHECK(journaled > 3);
    CHECK(journaled < 24);

    // A reader folds the journal into the stale manifest: no stray files, the samples there.
    auto [vrc, vsaid] = verify(dir, log);
    INFO(vsaid);
    CHECK(vrc == 0);
    CHECK_THAT(vsaid, Catch::Contains(fmt::format("{} captured files checked, 0 bad", journaled)) &&
                          !Catch::Contains("stray file"));

    // More inodes, and the resumed run ends with the bytes of an uninterrupted one.
    REQUIRE(disk.remount("nr_inodes=200", false));
    REQUIRE(run_btf(resume_args(dir, root / "board"), log) == 0);
    CHECK(verify(dir, log).first == 0);
    CHECK(test::dataset_bytes(dir) == test::dataset_bytes(ref));
}

TEST_CASE("e2e: a read-only dataset folder stops the resume with the first cause and the hint") {
    fs::path root = test::fresh_dir("e2e_readonly");
    fs::path schedule = write_quick_schedule(root);
    fs::path log = root / "log.txt";
    Tmpfs disk(root / "disk", "size=100m");
    if (!disk.mounted()) {
        WARN("cannot mount a tmpfs here (not root?): the read-only test is skipped");
        return;
    }
    fs::path dir = root / "disk" / "ds";
    {
        GrblSimulator sim(board(root / "board", "error:match=M8,nth=5; error:match=M8,nth=6"));
        CHECK(run_btf(start_args(schedule, dir, root / "board"), log) == 1);
    }
    REQUIRE(journal_lines(dir) == 4);
    GrblSimulator sim(board(root / "board"));
    REQUIRE(disk.remount("", true));
    int rc = run_btf(resume_args(dir, root / "board"), log);
    std::string said = test::read_bytes(log);
    INFO(said);
    CHECK(rc != 0);
    CHECK_THAT(said, Catch::Contains("the dataset folder cannot be written") &&
                         Catch::Contains("read-only") &&
                         Catch::Contains("resume with: btf capture --resume " + dir.string()));
    REQUIRE(disk.remount("", false));
    REQUIRE(run_btf(resume_args(dir, root / "board"), log) == 0);
    auto [vrc, vsaid] = verify(dir, log);
    CHECK(vrc == 0);
    CHECK_THAT(vsaid, Catch::Contains("intact and complete"));
}

namespace {

/// schedule.yaml's text with the light tilt of step `index` set to `tilt`.
std::string with_light_tilt(const std::string& yaml, int index, const std::string& tilt) {
    std::string out = yaml;
    size_t at = out.find("steps:\n");
    for (int i = 0; i <= index; ++i) at = out.find("\n  - {view:", at + 1);
    size_t from = out.find("light_tilt: ", at) + 12;
    out.replace(from, out.find('}', from) - from, tilt);
    return out;
}

}  // namespace

TEST_CASE("e2e: a schedule step that points elsewhere than its pair is refused before motion") {
    fs::path root = test::fresh_dir("e2e_tampered");
    fs::path schedule = write_quick_schedule(root);
    fs::path log = root / "log.txt";
    std::string good = test::read_bytes(schedule);
    fs::path bad = root / "bad.yaml";
    write_file_atomically(bad, with_light_tilt(good, 3, "10"));
    GrblSimulator sim(board(root / "board"));
    int rc = run_btf(start_args(bad, root / "never", root / "board"), log);
    std::string said = test::read_bytes(log);
    INFO(said);
    CHECK(rc == 2);
    CHECK_THAT(said, Catch::Contains("btf: error: " + bad.string() + ": steps[3]") &&
                         Catch::Contains("point the light at theta=10.00") &&
                         Catch::Contains("deg from its pair's theta="));
    CHECK_FALSE(fs::exists(root / "never"));
    CHECK(sim.lines_received() == 0);  // nothing was sent: no motion

    // A capture whose stored schedule was edited afterwards: a resume refuses it, and verify
    // does not call the folder intact.
    fs::path dir = root / "ds";
    REQUIRE(run_btf(start_args(schedule, dir, root / "board"), log) == 0);
    write_file_atomically(dir / "inputs" / "schedule.yaml", with_light_tilt(good, 3, "10"));
    auto [vrc, vsaid] = verify(dir, log);
    INFO(vsaid);
    CHECK(vrc == 1);
    CHECK_THAT(vsaid, Catch::Contains("problem: " + (dir / "inputs" / "schedule.yaml").string() +
                                      ": steps[3]") &&
                          !Catch::Contains("intact and complete"));
    CHECK(run_btf(resume_args(dir, root / "board"), log) == 2);
    CHECK_THAT(test::read_bytes(log), Catch::Contains("steps[3]"));
}

TEST_CASE("e2e: SIGTERM during homing or a move halts the board at once and says how to resume") {
    fs::path root = test::fresh_dir("e2e_sigterm");
    fs::path schedule = write_quick_schedule(root);
    fs::path dir = root / "ds", log = root / "log.txt";
    using Clock = std::chrono::steady_clock;
    // A board at real speed: homing and moves take seconds.
    auto slow = [&] {
        GrblSimulatorOptions o = board(root / "board");
        o.time_scale = 1;
        return o;
    };
    for (GrblState during : {GrblState::Home, GrblState::Run}) {
        INFO("during " << grbl_state_name(during));
        GrblSimulator sim(slow());
        std::vector<std::string> args = during == GrblState::Home
                                            ? start_args(schedule, dir, root / "board")
                                            : resume_args(dir, root / "board");
        // The first run starts without --trust-position and homes; the second trusts the
        // position (it resumes after the first run's reset) so that a move comes first.
        if (during == GrblState::Run) args.push_back("--trust-position");
        pid_t pid = spawn(args, log);
        auto t0 = Clock::now();
        while (sim.state() != during && Clock::now() - t0 < std::chrono::seconds(60))
            std::this_thread::sleep_for(std::chrono::milliseconds(5));
        REQUIRE(sim.state() == during);
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
        auto signalled = Clock::now();
        ::kill(pid, SIGTERM);
        int rc = wait_for(pid);
        double took = std::chrono::duration<double>(Clock::now() - signalled).count();
        std::string said = test::read_bytes(log);
        INFO(said);
        CHECK(rc == 143);
        CHECK(took < 3.0);
        CHECK(sim.state() != GrblState::Run);
        CHECK(sim.state() != GrblState::Home);
        CHECK_THAT(said, Catch::Contains("soft reset sent") &&
                             Catch::Contains("resume with: btf capture --resume " + dir.string()));
    }
    GrblSimulator fast_board(board(root / "board"));
    REQUIRE(run_btf(resume_args(dir, root / "board"), log) == 0);
    CHECK(verify(dir, log).first == 0);
}
