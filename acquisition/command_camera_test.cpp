#include "acquisition/command_camera.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <thread>

#include "core/atomic_file.h"
#include "core/clock.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

struct Fixture {
    fs::path dir = test::fresh_dir("cmdcam");
    fs::path png = dir / "frame.png";
    Fixture() {
        std::vector<uint8_t> px(6 * 4 * 3);
        for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t(i * 5);
        write_png8(png, 6, 4, 3, px);
        // A stand-in for gphoto2: copies a frame, fails, hangs or writes nothing by mode.
        write_file_atomically(
            dir / "cam.sh",
            "#!/bin/sh\n"
            "mode=$1; out=$2; echo \"cam $mode $3 $4\" >> \"$(dirname \"$0\")/calls\"\n"
            "case $mode in\n"
            "  ok) cp \"$(dirname \"$0\")/frame.png\" \"$out\" ;;\n"
            "  fail) echo 'PTP I/O error' >&2; exit 3 ;;\n"
            "  hang) sleep 30 & wait ;;\n"
            "  none) exit 0 ;;\n"
            "esac\n");
    }
    CommandCamera camera(const std::string& mode, double timeout = 5) {
        CommandCameraOptions o;
        o.command_template =
            "sh " + shell_quote((dir / "cam.sh").string()) + " " + mode + " {path} {view} {light}";
        o.scratch_dir = dir;
        o.extension = "png";
        o.timeout_s = timeout;
        o.srgb = false;
        return CommandCamera(o);
    }
};

CaptureRequest request();

/// The message of the CameraError a capture throws ("no CameraError" otherwise).
std::string camera_error(CommandCamera camera) {
    try {
        camera.capture(request());
    } catch (const CameraError& e) {
        return e.what();
    }
    return "no CameraError";
}

CaptureRequest request() {
    CaptureRequest r;
    r.step = 4;
    r.view = 2;
    r.light = 7;
    return r;
}

}  // namespace

TEST_CASE("command camera: substitutes placeholders and reads the file it wrote") {
    Fixture f;
    CommandCamera cam = f.camera("ok");
    Image img = cam.capture(request());
    REQUIRE(img.width() == 6);
    REQUIRE(img.height() == 4);
    CHECK(img.at(1, 0, 0) == Approx(15.0 / 255.0));
    CHECK(test::read_bytes(f.dir / "calls") == "cam ok 2 7\n");
    CHECK_FALSE(fs::exists(f.dir / ".capture-v002_l007.png"));  // scratch file removed
    CHECK_THAT(cam.command_for(request(), "/a b/it's.png"),
               Catch::Contains("'/a b/it'\\''s.png' 2 7"));
}

TEST_CASE("command camera: failures say why and are retryable CameraErrors") {
    Fixture f;
    CHECK_THAT(camera_error(f.camera("fail")),
               Catch::Contains("exit status 3 (it said: PTP I/O error)"));
    CHECK_THAT(camera_error(f.camera("none")), Catch::Contains("wrote no file"));
}

TEST_CASE("command camera: a hanging command is killed, children included, at the timeout") {
    Fixture f;
    auto t0 = std::chrono::steady_clock::now();
    CHECK_THAT(camera_error(f.camera("hang", 0.3)), Catch::Contains("timed out after 0.3 s"));
    CHECK(seconds_since(t0) < 3);
}

TEST_CASE("command camera: a stop request abandons the capture") {
    Fixture f;
    std::atomic<bool> stop{false};
    CaptureRequest r = request();
    r.abandon = &stop;
    std::thread t([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(200));
        stop = true;
    });
    CHECK_THROWS_AS(f.camera("hang", 20).capture(r), CaptureAbandoned);
    t.join();
}

TEST_CASE("command camera: bad templates are input errors") {
    CommandCameraOptions o;
    o.command_template = "gphoto2 --capture-image";
    CHECK_THROWS_WITH(CommandCamera(o), Catch::Contains("has no {path} placeholder"));
    o.command_template = "cp x {path} {frame}";
    CHECK_THROWS_WITH(CommandCamera(o), Catch::Contains("unknown placeholder '{frame}'"));
}
