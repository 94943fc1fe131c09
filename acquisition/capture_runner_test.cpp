#include "acquisition/capture_runner.h"

#include <catch2/catch.hpp>

#include <cmath>
#include <fstream>
#include <map>
#include <set>

#include "core/capture_header.h"
#include "dataset/dataset_inspect.h"
#include "dataset/journal.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

/// A camera whose picture is a pure function of the request (like the simulator), with
/// scripted failures: `fail_first[index] = n` fails the first n attempts of that sample.
class ScriptedCamera : public Camera {
  public:
    std::map<uint64_t, int> fail_first;
    std::function<void(const CaptureRequest&)> before;  // e.g. request a stop
    int calls = 0;
    bool parallel = true;

    std::string description() const override { return "scripted test camera"; }
    bool concurrent() const override { return parallel; }
    Image capture(const CaptureRequest& r) override {
        {
            std::lock_guard lock(mutex_);
            ++calls;
            if (before) before(r);
            auto it = fail_first.find(r.sample_index);
            if (it != fail_first.end() && it->second > 0) {
                --it->second;
                throw CameraError("scripted failure");
            }
        }
        Image img(8, 6, 3);
        for (int y = 0; y < 6; ++y)
            for (int x = 0; x < 8; ++x)
                for (int c = 0; c < 3; ++c)
                    img.at(x, y, c) =
                        float(std::sin(double(r.seed % 97 + r.sample_index) + x + 10 * y + 3 * c) *
                                  r.view_dir.z() * r.light_dir.z() +
                              1.0);
        return img;
    }

  private:
    std::mutex mutex_;
};

/// An in-memory rig: arrives exactly (or off by `error_deg` on the turntable), and fails
/// moves as scripted: `faults[k]` is thrown by the k-th move_to call (0-based).
class ScriptedRig : public CaptureRig {
  public:
    std::map<int, RigFault> faults;
    int moves = 0, homes = 0, reconnects = 0, triggers = 0;
    double error_deg = 0;
    std::vector<std::string> events;

    std::string description() const override { return "scripted test rig"; }
    void home() override {
        ++homes;
        events.push_back("home");
    }
    AxisPositions move_to(const AxisPositions& t) override {
        int k = moves++;
        auto it = faults.find(k);
        if (it != faults.end()) {
            events.push_back("fault");
            throw it->second;
        }
        events.push_back("move");
        AxisPositions r = t;
        r.deg[0] += error_deg;
        return r;
    }
    void trigger() override { ++triggers; }
    void reconnect() override {
        ++reconnects;
        events.push_back("reconnect");
    }
};

/// Forward kinematics of the test rig: axes 0/1 are the view's phi/theta, 2/3 the light's.
ViewLight test_forward(const AxisPositions& a) {
    return {Direction::from_spherical(Degrees(a.deg[1]), Degrees(a.deg[0])),
            Direction::from_spherical(Degrees(a.deg[3]), Degrees(a.deg[2]))};
}

Dataset base(const fs::path& dir) {
    Dataset d = make_dataset(dir, test::small_sampling(4, 3), "test rig", "scripted test camera", 5,
                             8, 6, 3);
    d.find(3, 0)->status = SampleStatus::Excluded;
    d.find(3, 0)->reason = "too close";
    return d;
}

/// Steps in a fixed order (lights outer), axis targets encoding the directions.
std::vector<CaptureStep> steps_for(const Dataset& d) {
    std::vector<CaptureStep> steps;
    for (const auto& l : d.sampling.lights)
        for (const auto& v : d.sampling.views) {
            if (d.find(v.id, l.id)->status == SampleStatus::Excluded) continue;
            CaptureStep s;
            s.view = v.id;
            s.light = l.id;
            s.axes.deg = {v.direction.phi_deg().value, v.direction.theta_deg().value,
                          l.direction.phi_deg().value, l.direction.theta_deg().value};
            s.move_s = 1.5;
            steps.push_back(s);
        }
    return steps;
}

struct Logged {
    std::vector<std::string> lines;
    std::mutex mutex;
    std::function<void(const std::string&)> sink() {
        return [this](const std::string& s) {
            std::lock_guard lock(mutex);
            lines.push_back(s);
        };
    }
    bool contains(const std::string& what) {
        for (const auto& l : lines)
            if (l.find(what) != std::string::npos) return true;
        return false;
    }
};

CaptureOptions quiet_options(Logged& log) {
    CaptureOptions o;
    o.quiet = true;
    o.camera_retry_wait_s = 0;
    o.rig_backoff_s = 0.01;
    o.keep_free_bytes = 0;
    o.manifest_every = 2;
    o.log = log.sink();
    return o;
}

CaptureReport capture(const fs::path& dir, bool resume, ScriptedCamera& cam, ScriptedRig* rig,
                      const CaptureOptions& o) {
    Dataset d = open_capture_dataset(base(dir), resume, o.log);
    std::vector<CaptureStep> steps = steps_for(d);
    RigConnection conn{rig, test_forward};
    return run_capture(d, steps, cam, rig ? &conn : nullptr, o);
}

}  // namespace

TEST_CASE("runner: render-only captures every pair, deterministic in any order") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path a = test::fresh_dir("run_a"), b = test::fresh_dir("run_b");
    ScriptedCamera cam_a, cam_b;
    cam_b.parallel = false;
    CaptureReport ra = capture(a, false, cam_a, nullptr, o);
    capture(b, false, cam_b, nullptr, o);
    CHECK(ra.captured == 11);
    CHECK(ra.missing == 0);
    CHECK_FALSE(ra.stopped);
    Dataset d = read_dataset(a);
    CHECK(d.count(SampleStatus::Captured) == 11);
    CHECK(d.count(SampleStatus::Excluded) == 1);
    CHECK(d.find(3, 0)->reason == "too close");
    VerifyOptions vo;
    vo.quiet = true;
    vo.decode_images = true;
    CHECK(verify_dataset(d, vo).complete());
    CHECK(read_journal(a).size() == 11);
    CHECK(test::dataset_bytes(a) == test::dataset_bytes(b));  // parallel and sequential: same bytes
    ImageAttributes attrs;
    read_image(a / "images/v002_l001.exr", &attrs);
    CaptureHeader h = read_capture_header(attrs, "v002_l001.exr");
    CHECK(h.view.theta_deg().value == Approx(30));
    CHECK(h.seed == 5);
}

TEST_CASE(
    "runner: a run into an existing capture is refused — resuming a complete one is a no-op") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path dir = test::fresh_dir("run_twice");
    ScriptedCamera cam;
    capture(dir, false, cam, nullptr, o);
    CHECK_THROWS_WITH(capture(dir, false, cam, nullptr, o),
                      Catch::Contains("already holds a capture; use --resume"));
    int calls = cam.calls;
    CaptureReport r = capture(dir, true, cam, nullptr, o);
    CHECK(r.already == 11);
    CHECK(r.captured == 0);
    CHECK(cam.calls == calls);
    CHECK_THROWS_WITH(capture(test::fresh_dir("run_none"), true, cam, nullptr, o),
                      Catch::Contains("no capture to resume here"));
}

TEST_CASE("runner: rig mode follows the schedule and records the directions reached") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path dir = test::fresh_dir("run_rig");
    ScriptedCamera cam;
    ScriptedRig rig;
    rig.error_deg = 0.5;  // the turntable lands half a degree off
    CaptureReport r = capture(dir, false, cam, &rig, o);
    CHECK(r.captured == 11);
    CHECK(rig.homes == 1);
    CHECK(rig.events.front() == "home");
    CHECK(rig.moves == 11);
    CHECK(rig.triggers == 11);
    Dataset d = read_dataset(dir);
    const DatasetEntry& e = *d.find(2, 1);  // view (30, 120): reached phi 120.5
    CHECK(e.view_requested.phi_deg().value == Approx(120));
    CHECK(e.view_achieved.phi_deg().value == Approx(120.5));
    ImageAttributes attrs;
    read_image(dir / e.file, &attrs);
    CHECK(std::get<double>(attrs.at("btf:view_phi_deg")) == Approx(120.5));
    CHECK(std::get<double>(attrs.at("btf:view_requested_phi_deg")) == Approx(120));
    // the journal is in schedule order: lights outer
    auto j = read_journal(dir);
    REQUIRE(j.size() == 11);
    CHECK(j[0].light == 0);
    CHECK(j[1].view == 1);
    CHECK(j[4].light == 1);
}

TEST_CASE("runner: stopped runs resume to the same bytes as an uninterrupted run") {
    fs::path whole = test::fresh_dir("run_whole");
    {
        Logged log;
        ScriptedCamera cam;
        ScriptedRig rig;
        capture(whole, false, cam, &rig, quiet_options(log));
    }
    for (int stop_after : {1, 4, 10}) {
        Logged log;
        CaptureOptions o = quiet_options(log);
        RunControl control;
        o.control = &control;
        fs::path dir = test::fresh_dir("run_stop" + std::to_string(stop_after));
        ScriptedCamera cam;
        cam.before = [&](const CaptureRequest& r) {
            if (cam.calls == stop_after) control.stop = true;  // finish this one, then stop
        };
        ScriptedRig rig;
        CaptureReport r1 = capture(dir, false, cam, &rig, o);
        CHECK(r1.stopped);
        CHECK(r1.captured == size_t(stop_after));
        CHECK(read_dataset(dir).count(SampleStatus::Captured) == size_t(stop_after));

        ScriptedCamera cam2;
        ScriptedRig rig2;
        CaptureOptions o2 = quiet_options(log);
        CaptureReport r2 = capture(dir, true, cam2, &rig2, o2);
        CHECK(r2.already == size_t(stop_after));
        CHECK(r2.captured == size_t(11 - stop_after));
        CHECK(rig2.events.front() == "home");  // re-homed before moving
        CHECK(test::dataset_bytes(dir) == test::dataset_bytes(whole));
    }
}

TEST_CASE("runner: a stop during a parallel render records every picture already taken") {
    for (int stop_at : {1, 3, 6}) {
        INFO("stop at call " << stop_at);
        Logged log;
        CaptureOptions o = quiet_options(log);
        RunControl control;
        o.control = &control;
        fs::path dir = test::fresh_dir("run_stop_parallel" + std::to_string(stop_at));
        ScriptedCamera cam;  // concurrent: several pairs in flight when the stop comes
        cam.before = [&](const CaptureRequest&) {
            if (cam.calls == stop_at) control.stop = true;
        };
        CaptureReport r = capture(dir, false, cam, nullptr, o);
        CHECK(r.stopped);
        CHECK(r.captured == size_t(cam.calls));  // none rendered is dropped
        CHECK(read_journal(dir).size() == size_t(cam.calls));
        ScriptedCamera cam2;
        CaptureReport r2 = capture(dir, true, cam2, nullptr, quiet_options(log));
        CHECK(r2.captured == size_t(11 - cam.calls));
    }
}

TEST_CASE("runner: abandon gives up the current sample without recording it") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    RunControl control;
    o.control = &control;
    fs::path dir = test::fresh_dir("run_abandon");
    ScriptedCamera cam;
    cam.parallel = false;
    cam.fail_first[2] = 100;  // sample 2 keeps failing; the user gives up during its retries
    cam.before = [&](const CaptureRequest& r) {
        if (r.sample_index == 2) control.abandon = true;
    };
    o.camera_retry_wait_s = 5;
    CaptureReport r = capture(dir, false, cam, nullptr, o);
    CHECK(r.stopped);
    CHECK(r.captured == 2);
    CHECK(read_dataset(dir).find(0, 2)->status == SampleStatus::Missing);
    CHECK(read_journal(dir).size() == 2);
}

TEST_CASE("runner: camera failures are retried, then the sample is missing and the run goes on") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path dir = test::fresh_dir("run_camfail");
    ScriptedCamera cam;
    cam.fail_first[1] = 2;    // succeeds on the 3rd attempt
    cam.fail_first[4] = 100;  // never succeeds
    CaptureReport r = capture(dir, false, cam, nullptr, o);
    CHECK(r.captured == 10);
    CHECK(r.missing == 1);
    Dataset d = read_dataset(dir);
    CHECK(d.find(0, 1)->status == SampleStatus::Captured);
    const DatasetEntry& bad = *d.find(1, 1);  // index 4 = view 1 light 1
    CHECK(bad.status == SampleStatus::Missing);
    CHECK(bad.reason == "camera failed 3 times: scripted failure");
    CHECK(log.contains("view 1 light 1: camera failed (attempt 3/3): scripted failure"));
    CHECK(log.contains("view 0 light 1: camera failed (attempt 2/3)"));

    // a resume retries what is missing, and keeps the rest
    ScriptedCamera fixed;
    CaptureReport again = capture(dir, true, fixed, nullptr, o);
    CHECK(again.captured == 1);
    CHECK(fixed.calls == 1);
    CHECK(read_dataset(dir).count(SampleStatus::Captured) == 11);
}

TEST_CASE("runner: with stop-on-camera-failure the run stops and says how to resume") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    o.stop_on_camera_failure = true;
    fs::path dir = test::fresh_dir("run_camstop");
    ScriptedCamera cam;
    cam.parallel = false;
    cam.fail_first[3] = 100;
    CHECK_THROWS_WITH(capture(dir, false, cam, nullptr, o),
                      Catch::Contains("view 1 light 0: camera failed 3 times") &&
                          Catch::Contains("resume with: btf capture --resume"));
    Dataset d = read_dataset(dir);  // the manifest was written on the way out
    CHECK(d.count(SampleStatus::Captured) == 3);
    CHECK(d.find(1, 0)->status == SampleStatus::Missing);
}

TEST_CASE("runner: rig faults pause, reconnect with back-off, re-home, and go on") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path dir = test::fresh_dir("run_rigfault");
    ScriptedCamera cam;
    ScriptedRig rig;
    rig.faults.emplace(3, RigFault("controller hung up (USB disconnect?)", true));
    rig.faults.emplace(4, RigFault("controller hung up (USB disconnect?)", true));
    CaptureReport r = capture(dir, false, cam, &rig, o);
    CHECK(r.captured == 11);
    CHECK(rig.reconnects == 2);
    CHECK(rig.homes == 3);
    // after each fault: reconnect, home, and only then a move
    std::vector<std::string> expect = {"home", "move",  "move",      "move", "fault", "reconnect",
                                       "home", "fault", "reconnect", "home", "move"};
    CHECK(std::vector<std::string>(rig.events.begin(), rig.events.begin() + 11) == expect);
    CHECK(log.contains("rig: controller hung up (USB disconnect?) (moving to view"));
    CHECK(log.contains("reconnecting in 0.0 s (attempt 1/4), then homing again"));
    CHECK(log.contains("attempt 2/4"));
}

TEST_CASE("runner: an unsafe rig fault or too many reconnects stop the run cleanly") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    ScriptedCamera cam;
    {
        fs::path dir = test::fresh_dir("run_rigalarm");
        ScriptedRig rig;
        rig.faults.emplace(2, RigFault("ALARM:1 hard limit triggered", false));
        CHECK_THROWS_WITH(capture(dir, false, cam, &rig, o),
                          Catch::Contains("ALARM:1 hard limit triggered; this needs a person") &&
                              Catch::Contains("--resume"));
        CHECK(rig.reconnects == 0);
        CHECK(read_dataset(dir).count(SampleStatus::Captured) == 2);
    }
    {
        fs::path dir = test::fresh_dir("run_riggone");
        ScriptedRig rig;
        for (int k = 1; k < 10; ++k) rig.faults.emplace(k, RigFault("no reply in 5 s", true));
        o.rig_recoveries = 3;
        CHECK_THROWS_WITH(capture(dir, false, cam, &rig, o),
                          Catch::Contains("still failing after 3 reconnects (no reply in 5 s)"));
        CHECK(rig.reconnects == 3);
        CHECK(read_dataset(dir).count(SampleStatus::Captured) == 1);
    }
}

TEST_CASE("runner: resume redoes damaged files and survives a torn journal and temporaries") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    fs::path dir = test::fresh_dir("run_damage"), whole = test::fresh_dir("run_damage_ref");
    ScriptedCamera cam;
    capture(whole, false, cam, nullptr, o);
    capture(dir, false, cam, nullptr, o);
    // a crash while writing the journal and an image, and a file damaged since
    std::ofstream(dir / "journal.log", std::ios::app) << "sample\tview=3\tlight=2\tsta";
    std::ofstream(dir / "images/.v003_l002.tmp-99-0.exr") << "partial";
    std::string bytes = test::read_bytes(dir / "images/v001_l002.exr");
    bytes[bytes.size() - 5] ^= 0x40;
    std::ofstream(dir / "images/v001_l002.exr", std::ios::binary) << bytes;
    ScriptedCamera cam2;
    size_t redone = 0;
    Dataset d = open_capture_dataset(base(dir), true, log.sink(), &redone);
    CHECK(redone == 1);
    CHECK(log.contains("v001_l002.exr (view 1 light 2): checksum"));
    CHECK_FALSE(fs::exists(dir / "images/.v003_l002.tmp-99-0.exr"));
    CaptureReport r = run_capture(d, {}, cam2, nullptr, o);
    CHECK(r.captured == 1);
    // The journal records the history: the damaged sample, redone, is journaled a second
    // time. Everything else matches to the byte.
    auto got = test::dataset_bytes(dir), want = test::dataset_bytes(whole);
    CHECK(got.at("journal.log") != want.at("journal.log"));
    got.erase("journal.log");
    want.erase("journal.log");
    CHECK(got == want);
}

TEST_CASE("runner: no space or an unusable folder stops before any work") {
    Logged log;
    CaptureOptions o = quiet_options(log);
    ScriptedCamera cam;
    o.keep_free_bytes = uint64_t(1) << 62;  // more than any disk has free
    fs::path dir = test::fresh_dir("run_full");
    CHECK_THROWS_WITH(capture(dir, false, cam, nullptr, o),
                      Catch::Contains("not enough disk space") && Catch::Contains("--resume"));
    CHECK(cam.calls == 0);
    o.keep_free_bytes = 0;
    fs::path file = test::fresh_dir("run_notdir") / "plain";
    std::ofstream(file) << "x";
    CHECK_THROWS_WITH(capture(file / "ds", false, cam, nullptr, o),
                      Catch::Contains("cannot create the dataset folder"));
    CHECK(cam.calls == 0);
}
