// End-to-end tests of `btf plan`: the built program, run as a user would.
#include <catch2/catch.hpp>

#include <sys/wait.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "rig/rig_model.h"
#include "rig/schedule.h"
#include "tests/btf_command.h"

namespace fs = std::filesystem;

using btf::test::kSmallSampling;
using btf::test::run_btf;
using btf::test::scratch_dir;

TEST_CASE("btf plan: a bad rig file exits 2 with one line naming file:line and key") {
    fs::path dir = scratch_dir("bad_rig");
    std::string rig(btf::builtin_rig_yaml("arm4"));
    rig.replace(rig.find("max_rate_deg_per_min: 1200"), 26, "max_rate_deg_per_min: 0");
    std::ofstream(dir / "rig.yaml") << rig;
    auto r =
        run_btf("plan --rig " + (dir / "rig.yaml").string() + " -o " + (dir / "s.yaml").string());
    CHECK(r.status == 2);
    CHECK(r.output ==
          "btf: error: " + (dir / "rig.yaml").string() +
              ":9: key 'axes.camera_tilt.max_rate_deg_per_min': 0 is outside [1, 1e+06]\n");
    CHECK_FALSE(fs::exists(dir / "s.yaml"));

    std::ofstream(dir / "rig2.yaml") << rig.substr(0, rig.find("controllers:"));
    r = run_btf("plan --rig " + (dir / "rig2.yaml").string() + " -o " + (dir / "s.yaml").string());
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("key 'controllers': missing required key"));
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
}

TEST_CASE("btf plan: bad options exit 2 with one line") {
    fs::path dir = scratch_dir("bad_options");
    auto r = run_btf("plan --order fast -o " + (dir / "s.yaml").string());
    CHECK(r.status == 2);
    CHECK(r.output == "btf: error: --order: 'fast' is not an order (optimized, naive)\n");
    r = run_btf("plan --plot plan.jpg -o " + (dir / "s.yaml").string());
    CHECK(r.status == 2);
    CHECK(r.output == "btf: error: --plot: 'plan.jpg' must end in .svg or .png\n");
    r = run_btf("plan --sampling nope -o " + (dir / "s.yaml").string());
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::StartsWith("btf: error: sampling 'nope': neither a preset"));
    r = run_btf("plan");
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("--out is required"));
    CHECK_FALSE(fs::exists(dir / "s.yaml"));
}

TEST_CASE("btf plan writes a schedule read_schedule accepts, a plot, and the summary") {
    fs::path dir = scratch_dir("plan");
    std::ofstream(dir / "small.yaml") << kSmallSampling;
    auto r = run_btf("-q plan --sampling " + (dir / "small.yaml").string() + " -o " +
                     (dir / "schedule.yaml").string() + " --plot " + (dir / "plan.svg").string());
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("pairs requested  45"));
    CHECK_THAT(r.output, Catch::Contains("pairs scheduled  44"));
    CHECK_THAT(r.output, Catch::Contains("pairs excluded   1 (1 below the minimum separation"));
    CHECK_THAT(r.output, Catch::Contains("estimated total  0:"));
    CHECK_THAT(r.output, Catch::Contains("naive order      0:"));
    btf::Schedule s = btf::read_schedule(dir / "schedule.yaml");
    CHECK(s.steps.size() == 44);
    CHECK(s.excluded.size() == 1);
    CHECK(s.sampling.name == "small");
    CHECK(s.rig.name == "arm4");
    std::ifstream svg(dir / "plan.svg");
    std::string head;
    std::getline(svg, head);
    CHECK_THAT(head, Catch::StartsWith("<svg "));

    r = run_btf("plan --order naive --sampling " + (dir / "small.yaml").string() + " -o " +
                (dir / "naive.yaml").string() + " --plot " + (dir / "naive.png").string());
    REQUIRE(r.status == 0);
    CHECK(btf::read_schedule(dir / "naive.yaml").order == "naive");
    CHECK(fs::file_size(dir / "naive.png") > 1000);
}

TEST_CASE("btf plan --help explains every option") {
    auto r = run_btf("plan --help");
    CHECK(r.status == 0);
    for (const char* opt : {"--rig", "--sampling", "--order", "--out", "--output", "--plot",
                            "--seed", "naive", "tensortextures-777", "bonn-81", ".svg or .png"})
        CHECK_THAT(r.output, Catch::Contains(opt));
}
