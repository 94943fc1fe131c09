// End-to-end tests of `btf render`: the built program, real files, exit codes and messages.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>

#include "core/image.h"
#include "core/sampling.h"
#include "rig/rig_model.h"
#include "rig/schedule.h"
#include "tests/btf_command.h"

namespace fs = std::filesystem;
using namespace btf;

namespace {

test::BtfRun run(const std::string& args) {
    return test::run_btf(args);
}

fs::path fresh_dir(const std::string& name) {
    // Unique per process: other checkouts may run these tests at the same time.
    fs::path dir =
        fs::temp_directory_path() / ("btf_render_cli_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

size_t count_lines(const std::string& s) {
    size_t n = 0;
    for (char c : s) n += c == '\n';
    return n;
}

}  // namespace

TEST_CASE("btf render: a single capture is an EXR with the angles, surface and seed") {
    fs::path dir = fresh_dir("single");
    fs::path out = dir / "flat.exr", preview = dir / "flat.png";
    auto r =
        run("-q render --surface flat:size=16,albedo=0.5 --view 30,45 --light 60,120 --size 16 "
            "--spp 4 --seed 9 --pixel-format float -o " +
            out.string() + " --preview " + preview.string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    REQUIRE(fs::exists(preview));
    ImageAttributes attrs;
    Image img = read_image(out, &attrs);
    REQUIRE(img.width() == 16);
    REQUIRE(img.channels() == 3);
    double expected = 0.5 / std::numbers::pi * std::cos(60 * std::numbers::pi / 180);
    for (float v : img.values()) REQUIRE(v == Approx(expected).epsilon(1e-5));
    CHECK(std::get<double>(attrs.at("btf:view_theta_deg")) == Approx(30));
    CHECK(std::get<double>(attrs.at("btf:view_phi_deg")) == Approx(45));
    CHECK(std::get<double>(attrs.at("btf:light_theta_deg")) == Approx(60));
    CHECK(std::get<double>(attrs.at("btf:light_phi_deg")) == Approx(120));
    CHECK(std::get<std::string>(attrs.at("btf:surface")) == "flat:size=16,albedo=0.5,height=0");
    CHECK(std::get<int>(attrs.at("btf:seed")) == 9);
}

TEST_CASE("btf render: bad input is one line, exit 2, and leaves no output file") {
    fs::path dir = fresh_dir("bad");
    // A NaN height map, and maps of mismatched sizes.
    Image nan_map(8, 8, 1, 0.0f);
    nan_map.at(3, 2, 0) = std::numeric_limits<float>::quiet_NaN();
    write_image(dir / "nan.exr", nan_map, {}, {PixelFormat::Float, "zip"});
    write_image(dir / "h8.exr", Image(8, 8, 1, 0.5f), {}, {PixelFormat::Float, "zip"});
    write_image(dir / "a4.exr", Image(4, 4, 3, 0.5f), {}, {PixelFormat::Float, "zip"});
    std::ofstream(dir / "garbage.png") << "not an image";

    const std::string ok_dirs = "--view 30,0 --light 45,90 --size 8 --spp 1";
    struct Case {
        std::string args, message;
    } cases[] = {
        {"--surface vgroove:slop=3 " + ok_dirs, "unknown key 'slop'"},
        {"--surface vgroove:slope_deg=abc " + ok_dirs,
         "key 'slope_deg': 'abc' is not a finite number"},
        {"--surface vgroove:period=7 " + ok_dirs, "key 'period'"},
        {"--surface marble " + ok_dirs, "unknown surface type"},
        {"--surface heightmap:file=" + (dir / "missing.png").string() + " " + ok_dirs,
         "missing.png"},
        {"--surface heightmap:file=" + (dir / "garbage.png").string() + " " + ok_dirs,
         "garbage.png"},
        {"--surface heightmap:file=" + (dir / "nan.exr").string() + " " + ok_dirs,
         "height at pixel (3, 2) is nan"},
        {"--surface heightmap:file=" + (dir / "h8.exr").string() +
             ",albedo_map=" + (dir / "a4.exr").string() + " " + ok_dirs,
         "albedo map is 4 x 4"},
        {"--surface flat --view 100,0 --light 45,0",
         "--view: \"100,0\": theta 100 is outside [0, 90] degrees"},
        {"--surface flat --view 30,0 --light -5,0", "--light: \"-5,0\": theta -5 is outside"},
        {"--surface flat --view 30 --light 45,0", "--view: \"30\" is not THETA,PHI in degrees"},
        {"--surface flat --view 30,1e308 --light 45,0", "--view: \"30,1e308\": phi 1e+308"},
        {"--surface flat --view 90,0 --light 45,0", "too close to the horizon"},
        {"--surface flat --view 30,0 --light 45,0 --size 0", "size: 0"},
        {"--surface flat --view 30,0 --light 45,0 --spp 0", "spp: 0"},
        {"--surface flat --sampling no-such-set", "no-such-set"},
    };
    for (const Case& c : cases) {
        fs::path out = dir / "out.exr";
        auto r = run("render " + c.args + " -o " + out.string());
        INFO(c.args << "\n" << r.output);
        CHECK(r.status == 2);
        CHECK(r.output.find(c.message) != std::string::npos);
        CHECK(r.output.rfind("btf: error: ", 0) == 0);
        CHECK(count_lines(r.output) == 1);
        CHECK(!fs::exists(out));
    }
    // Nothing but the inputs is left in the folder: no temporary files either.
    size_t files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
    CHECK(files == 4);
}

TEST_CASE("btf render --sampling renders every pair into a folder") {
    fs::path dir = fresh_dir("set");
    std::ofstream(dir / "small.yaml")
        << "name: small\n"
           "views: [{theta_deg: 0, count: 1}, {theta_deg: 40, count: 2}]\n"
           "lights: [{theta_deg: 30, count: 2, phi_offset_deg: 10}]\n";
    auto r = run("-q render --surface vgroove:size=16,period=8 --sampling " +
                 (dir / "small.yaml").string() + " --size 16 --spp 1 --seed 4 --half -o " +
                 (dir / "out").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    for (int v = 0; v < 3; ++v)
        for (int l = 0; l < 2; ++l) {
            char name[32];
            std::snprintf(name, sizeof name, "v%03d_l%03d.exr", v, l);
            ImageAttributes attrs;
            Image img = read_image(dir / "out" / name, &attrs);
            CHECK(img.width() == 16);
            CHECK(std::get<int>(attrs.at("btf:view_id")) == v);
            CHECK(std::get<int>(attrs.at("btf:light_id")) == l);
            CHECK(std::get<double>(attrs.at("btf:light_theta_deg")) == Approx(30));
        }
    size_t files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "out")) ++files;
    CHECK(files == 6);
}

TEST_CASE("btf render: shadow, lamp, bounce and sensor options reach the renderer") {
    fs::path dir = fresh_dir("options");
    auto mean_of = [&](const std::string& extra) {
        fs::path out = dir / "o.exr";
        auto r =
            run("-q render --surface vgroove:size=16,period=8,slope_deg=50 --view 0,0 --light 70,0 "
                "--size 16 --spp 4 --pixel-format float -o " +
                out.string() + " " + extra);
        INFO(extra << "\n" << r.output);
        REQUIRE(r.status == 0);
        Image img = read_image(out);
        double s = 0;
        for (float v : img.values()) s += v;
        return s / double(img.size());
    };
    double base = mean_of("");
    CHECK(mean_of("--no-shadows") > 1.2 * base);
    CHECK(mean_of("--interreflection") > 1.05 * base);
    CHECK(mean_of("--irradiance 2") == Approx(2 * base).epsilon(1e-4));
    CHECK(mean_of("--light-radius 10") != Approx(base).epsilon(1e-3));

    // 6-bit sensor at exposure 2: every value is a multiple of 1 / (2 * 63).
    mean_of("--exposure 2 --bits 6 --read-noise 3");  // sensor settings imply --sensor
    Image img = read_image(dir / "o.exr");
    for (float v : img.values()) REQUIRE(v * 126 == Approx(std::round(v * 126)).margin(1e-3));

    auto bad = run("render --surface flat --view 0,0 --light 0,0 --sensor --exposure -1 -o " +
                   (dir / "x.exr").string());
    CHECK(bad.status == 2);
    CHECK(bad.output.find("exposure") != std::string::npos);
    CHECK(!fs::exists(dir / "x.exr"));
}

TEST_CASE("btf render --schedule renders the scheduled pairs and skips the excluded ones") {
    fs::path dir = fresh_dir("schedule");
    // Views and lights that coincide at the pole violate the rig's minimum separation.
    Sampling sampling =
        make_ring_sampling("tiny", {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 2, Degrees(0)}},
                           {{Degrees(0), 1, Degrees(0)}, {Degrees(45), 2, Degrees(90)}});
    Schedule schedule = plan_schedule(load_rig("arm4"), sampling);
    REQUIRE(!schedule.excluded.empty());
    write_schedule(dir / "schedule.yaml", schedule);
    auto r = run("-q render --surface flat:size=8 --schedule " + (dir / "schedule.yaml").string() +
                 " --size 8 --spp 1 -o " + (dir / "out").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    size_t files = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir / "out")) ++files;
    CHECK(files == schedule.steps.size());
    for (const ScheduleStep& step : schedule.steps) {
        char name[32];
        std::snprintf(name, sizeof name, "v%03d_l%03d.exr", step.view, step.light);
        ImageAttributes attrs;
        read_image(dir / "out" / name, &attrs);
        CHECK(std::get<double>(attrs.at("btf:view_theta_deg")) ==
              Approx(sampling.views[size_t(step.view)].direction.theta_deg().value));
    }
    for (const ExcludedPair& e : schedule.excluded) {
        char name[32];
        std::snprintf(name, sizeof name, "v%03d_l%03d.exr", e.view, e.light);
        CHECK(!fs::exists(dir / "out" / name));
    }
    auto both = run("render --surface flat --sampling bonn-81 --schedule " +
                    (dir / "schedule.yaml").string() + " -o " + (dir / "x").string());
    CHECK(both.status == 2);
    CHECK(both.output.find("not both") != std::string::npos);
}

TEST_CASE("btf render writes half-float EXR by default, like btf capture") {
    fs::path dir = fresh_dir("pixel_format");
    // Sensor noise keeps the pixels from compressing away: float files are about twice as big.
    auto size_of = [&](const std::string& extra) {
        fs::path out = dir / "p.exr";
        auto r =
            run("-q render --surface vgroove:size=32,period=8 --view 20,0 --light 40,0 "
                "--size 32 --spp 1 --exposure 2 --read-noise 30 -o " +
                out.string() + " " + extra);
        INFO(extra << "\n" << r.output);
        REQUIRE(r.status == 0);
        return fs::file_size(out);
    };
    const auto by_default = size_of(""), half = size_of("--pixel-format half"),
               full = size_of("--pixel-format float");
    CHECK(by_default == half);
    CHECK(full > 3 * half / 2);
}
