// End-to-end tests of what every btf command shares: the mistyped-command suggestion,
// --version, one error shape for a bad direction, -o/--out, defaults in --help, and the
// numbers in a written schedule.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "rig/schedule.h"
#include "tests/btf_command.h"

namespace fs = std::filesystem;

using btf::test::kSmallSampling;
using btf::test::run_btf;
using btf::test::scratch_dir;

TEST_CASE("btf: a mistyped command is named with the nearest one, exit 2") {
    auto r = run_btf("fitt --dataset x");
    CHECK(r.status == 2);
    CHECK(r.output == "btf: unknown command 'fitt'; did you mean 'fit'?\n");
    r = run_btf("-q rendr");
    CHECK(r.status == 2);
    CHECK(r.output == "btf: unknown command 'rendr'; did you mean 'render'?\n");
    r = run_btf("rig stauts");
    CHECK(r.status == 2);
    CHECK(r.output == "btf rig: unknown command 'stauts'; did you mean 'status'?\n");
    r = run_btf("dataset verfy x");
    CHECK(r.status == 2);
    CHECK(r.output == "btf dataset: unknown command 'verfy'; did you mean 'verify'?\n");
}

TEST_CASE("btf --version prints the project version") {
    auto r = run_btf("--version");
    CHECK(r.status == 0);
    CHECK(std::regex_match(r.output, std::regex("btf [0-9]+\\.[0-9]+\\.[0-9]+\n")));
}

TEST_CASE("btf: a bad direction gives the same error in every command") {
    const fs::path dir = scratch_dir("directions");
    const std::string out = (dir / "out.exr").string();
    const std::string commands[] = {
        "render --surface flat --size 8 -o " + out,
        "synth --model " + (dir / "none.ttex").string() + " -o " + out,
        "rig goto --connect-wait 0.1 --controller main=" + (dir / "no-port").string(),
    };
    for (const std::string& command : commands) {
        INFO(command);
        auto r = run_btf(command + " --view 30,abc --light 45,0");
        CHECK(r.status == 2);
        CHECK(r.output == "btf: error: --view: \"30,abc\" is not THETA,PHI in degrees\n");
        r = run_btf(command + " --view 30,0 --light 30,1e308");
        CHECK(r.status == 2);
        CHECK(r.output ==
              "btf: error: --light: \"30,1e308\": phi 1e+308 is outside [-360, 360] degrees\n");
        r = run_btf(command + " --view 91,0 --light 30,0");
        CHECK(r.status == 2);
        CHECK(r.output == "btf: error: --view: \"91,0\": theta 91 is outside [0, 90] degrees\n");
        CHECK(!fs::exists(out));
    }
}

TEST_CASE("btf rig: --controller takes one NAME=ADDRESS and leaves the positionals alone") {
    // Before, `--controller X turntable 300 --feed 200` gave turntable and 300 to
    // --controller and said "AXIS is required". The refused connection shows the jog's
    // arguments were read.
    for (const std::string args :
         {"rig jog --controller main=tcp:127.0.0.1:1 turntable 300 --feed 200",
          "rig jog --controller main=tcp:127.0.0.1:1 --controller main=tcp:127.0.0.1:1 "
          "camera_tilt -5 --feed 100"}) {
        INFO(args);
        const auto r = run_btf(args + " --connect-wait 0.1");
        CHECK(r.status != 0);
        CHECK(r.output.find("tcp:127.0.0.1:1: cannot connect") != std::string::npos);
        CHECK(r.output.find("is required") == std::string::npos);
    }
}

TEST_CASE("btf: -o, --out and --output name the same output") {
    const fs::path dir = scratch_dir("out");
    std::ofstream(dir / "small.yaml") << kSmallSampling;
    for (const char* flag : {"-o", "--out", "--output"}) {
        const fs::path path = dir / (std::string("s") + flag + ".yaml");
        auto r = run_btf("-q plan --sampling " + (dir / "small.yaml").string() + " " + flag + " " +
                         path.string());
        INFO(flag << "\n" << r.output);
        CHECK(r.status == 0);
        CHECK(fs::exists(path));
    }
    auto r =
        run_btf("-q render --surface flat:size=8 --view 0,0 --light 0,0 --size 8 --spp 1 --out " +
                (dir / "r.exr").string());
    CHECK(r.status == 0);
    CHECK(fs::exists(dir / "r.exr"));
}

TEST_CASE("btf: every command shows its defaults, the same seed and pixel format") {
    const std::regex seed("--seed [A-Z0-9]+=1\\s");
    const std::regex half("--pixel-format [^ ]*=half\\s");
    for (const char* command : {"render", "capture", "plan", "pipeline"}) {
        INFO(command);
        auto r = run_btf(std::string(command) + " --help");
        CHECK(r.status == 0);
        CHECK(std::regex_search(r.output, seed));
        if (std::string(command) == "render" || std::string(command) == "capture")
            CHECK(std::regex_search(r.output, half));
    }
    auto r = run_btf("capture --help");
    for (const char* shown :
         {"--size INT=256", "--spp INT=4", "--camera-attempts INT=3", "--camera-timeout FLOAT=30"})
        CHECK_THAT(r.output, Catch::Contains(shown));
    r = run_btf("render --help");
    CHECK_THAT(r.output, Catch::Contains("--size INT=256"));
}

TEST_CASE("btf plan: step times to the millisecond, with the cumulative time of each step") {
    const fs::path dir = scratch_dir("rounding");
    std::ofstream(dir / "small.yaml") << kSmallSampling;
    auto r = run_btf("-q plan --sampling " + (dir / "small.yaml").string() + " -o " +
                     (dir / "schedule.yaml").string());
    REQUIRE(r.status == 0);
    std::ifstream in(dir / "schedule.yaml");
    std::stringstream text;
    text << in.rdbuf();
    const std::regex step(
        "  - \\{view: [0-9]+, light: [0-9]+, axes: \\{[^}]*\\}, move_s: [0-9]+(\\.[0-9]{1,3})?, "
        "t_s: ([0-9]+(\\.[0-9]{1,3})?)\\}");
    const std::regex angle("-?[0-9]+\\.[0-9]{7,}");
    std::string line, last_t;
    size_t steps = 0;
    while (std::getline(text, line)) {
        std::smatch m;
        if (std::regex_match(line, m, step)) ++steps, last_t = m[2];
        CHECK_FALSE(std::regex_search(line, angle));
    }
    const btf::Schedule s = btf::read_schedule(dir / "schedule.yaml");
    CHECK(steps == s.steps.size());
    REQUIRE(!last_t.empty());
    CHECK(std::stod(last_t) == Approx(s.total_s).margin(1e-9));
}
