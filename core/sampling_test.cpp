#include "core/sampling.h"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <map>

#include "core/error.h"

using namespace btf;

namespace {
// theta (rounded degrees) -> the azimuths found on that ring, in id order.
std::map<int, std::vector<double>> rings_of(const std::vector<SampleDirection>& dirs) {
    std::map<int, std::vector<double>> out;
    for (const auto& s : dirs)
        out[int(std::lround(s.direction.theta_deg().value))].push_back(s.direction.phi_deg().value);
    return out;
}
}  // namespace

TEST_CASE("tensortextures-777: 37 views x 21 lights with the DESIGN.md rings") {
    Sampling s = load_sampling("tensortextures-777");
    CHECK(s.name == "tensortextures-777");
    REQUIRE(s.views.size() == 37);
    REQUIRE(s.lights.size() == 21);
    CHECK(s.pair_count() == 777);
    for (size_t i = 0; i < s.views.size(); ++i) CHECK(s.views[i].id == int(i));
    for (size_t i = 0; i < s.lights.size(); ++i) CHECK(s.lights[i].id == int(i));

    auto v = rings_of(s.views);
    REQUIRE(v.size() == 6);
    CHECK(v[0].size() == 1);
    CHECK(v[15].size() == 6);
    CHECK(v[30].size() == 6);
    CHECK(v[45].size() == 8);
    CHECK(v[60].size() == 8);
    CHECK(v[75].size() == 8);
    CHECK(v[30][0] == Approx(30));
    CHECK(v[30][1] == Approx(90));
    CHECK(v[60][0] == Approx(22.5));
    CHECK(v[60][7] == Approx(337.5));
    CHECK(v[15][5] == Approx(300));

    auto l = rings_of(s.lights);
    REQUIRE(l.size() == 4);
    CHECK(l[0].size() == 1);
    REQUIRE(l[25].size() == 4);
    CHECK(l[25][0] == Approx(45));
    CHECK(l[25][1] == Approx(135));
    CHECK(l[25][2] == Approx(225));
    CHECK(l[25][3] == Approx(315));
    CHECK(l[50].size() == 8);
    CHECK(l[75].size() == 8);
    CHECK(l[75][0] == Approx(22.5));

    // Ring order: ids go ring by ring, increasing theta, increasing azimuth within a ring.
    CHECK(s.views[0].direction.theta_deg().value == Approx(0).margin(1e-12));
    CHECK(s.views[1].direction.theta_deg().value == Approx(15));
    CHECK(s.views[7].direction.theta_deg().value == Approx(30));
    CHECK(s.views[36].direction.theta_deg().value == Approx(75));
    CHECK(s.lights[5].direction.theta_deg().value == Approx(50));
}

TEST_CASE("bonn-81: 81 directions on 6 rings, the same set for views and lights") {
    Sampling s = load_sampling("bonn-81");
    REQUIRE(s.views.size() == 81);
    REQUIRE(s.lights.size() == 81);
    CHECK(s.pair_count() == 6561);
    auto v = rings_of(s.views);
    CHECK(v[0].size() == 1);
    CHECK(v[15].size() == 6);
    CHECK(v[30].size() == 12);
    CHECK(v[45].size() == 18);
    CHECK(v[60].size() == 20);
    CHECK(v[75].size() == 24);
    CHECK(v[75][1] == Approx(15));
    for (size_t i = 0; i < 81; ++i)
        CHECK(s.views[i].direction.angle_to(s.lights[i].direction).value ==
              Approx(0).margin(1e-12));
}

TEST_CASE("sampling presets are listed and unknown names are rejected") {
    CHECK(sampling_preset_names() == std::vector<std::string>{"tensortextures-777", "bonn-81"});
    CHECK_THROWS_AS(load_sampling("no-such-preset-or-file"), InputError);
    CHECK_THROWS_WITH(load_sampling("no-such-preset-or-file"),
                      Catch::Contains("sampling 'no-such-preset-or-file'") &&
                          Catch::Contains("tensortextures-777"));
}

TEST_CASE("ring-list YAML files build samplings") {
    Sampling s = parse_sampling_yaml(
        "name: small\n"
        "views:\n"
        "  - {theta_deg: 0, count: 1}\n"
        "  - {theta_deg: 40, count: 3, phi_offset_deg: 10}\n"
        "lights:\n"
        "  - {theta_deg: 60, count: 2}\n",
        "small.yaml");
    CHECK(s.name == "small");
    REQUIRE(s.views.size() == 4);
    REQUIRE(s.lights.size() == 2);
    CHECK(s.views[1].direction.theta_deg().value == Approx(40));
    CHECK(s.views[1].direction.phi_deg().value == Approx(10));
    CHECK(s.views[3].direction.phi_deg().value == Approx(250));
    CHECK(s.lights[1].direction.phi_deg().value == Approx(180));
    CHECK(s.views[3].id == 3);

    // From a file on disk; the name defaults to the file's stem.
    auto path = std::filesystem::temp_directory_path() / "btf_sampling_test_rings.yaml";
    {
        std::ofstream f(path);
        f << "views: [{theta_deg: 20, count: 4}]\nlights: [{theta_deg: 0, count: 1}]\n";
    }
    Sampling f = load_sampling(path.string());
    CHECK(f.name == "btf_sampling_test_rings");
    CHECK(f.views.size() == 4);
    CHECK(f.lights.size() == 1);
    std::filesystem::remove(path);
}

TEST_CASE("ring-list YAML errors name file:line and the key") {
    auto bad = [](const std::string& text) { return parse_sampling_yaml(text, "s.yaml"); };
    CHECK_THROWS_WITH(bad("views: [{theta_deg: 0, count: 1}]\n"),
                      "s.yaml:1: key 'lights': missing required key");
    CHECK_THROWS_WITH(
        bad("views: [{theta_deg: 0, count: 1}]\nlights: [{theta_deg: 10, count: 2}]\nextra: 1\n"),
        "s.yaml:3: unknown key 'extra'");
    CHECK_THROWS_WITH(bad("views:\n  - {theta_deg: 0, count: 1}\n  - {theta_deg: 95, count: "
                          "2}\nlights: [{theta_deg: 10, count: 2}]\n"),
                      "s.yaml:3: key 'views[1].theta_deg': 95 is outside [0, 90)");
    CHECK_THROWS_WITH(
        bad("views: [{theta_deg: 10, count: 0}]\nlights: [{theta_deg: 10, count: 2}]\n"),
        "s.yaml:1: key 'views[0].count': 0 must be at least 1");
    CHECK_THROWS_WITH(
        bad("views: [{theta_deg: 0, count: 3}]\nlights: [{theta_deg: 10, count: 2}]\n"),
        Catch::Contains("key 'views[0].count': a ring at theta 0 holds 1 direction"));
    CHECK_THROWS_WITH(
        bad("views: [{theta_deg: ten, count: 1}]\nlights: [{theta_deg: 10, count: 2}]\n"),
        "s.yaml:1: key 'views[0].theta_deg': expected a number, got 'ten'");
    CHECK_THROWS_WITH(
        bad("views: [{theta_deg: 10, count: 1, phi: 3}]\nlights: [{theta_deg: 10, count: 2}]\n"),
        "s.yaml:1: unknown key 'views[0].phi'");
    CHECK_THROWS_WITH(bad("views: []\nlights: [{theta_deg: 10, count: 2}]\n"),
                      "s.yaml:1: key 'views': expected a non-empty list of rings");
}

TEST_CASE("between_rings: halfway between successive elevations, turned ring by ring") {
    const Sampling s = load_sampling("tensortextures-777");
    const std::vector<Ring> rings = between_rings(s.views, 3, Degrees(17));
    REQUIRE(rings.size() == 5);
    for (size_t i = 0; i < rings.size(); ++i) {
        CHECK(rings[i].theta.value == Approx(7.5 + 15.0 * double(i)));
        CHECK(rings[i].count == 3);
        CHECK(rings[i].phi_offset.value == Approx(17 + 120 * 0.37 * double(i)));
    }
    // A single ring: one ring halfway up to it, never below 5 degrees.
    const Sampling one =
        make_ring_sampling("one", {{Degrees(40), 4, Degrees(0)}}, {{Degrees(8), 2, Degrees(0)}});
    const std::vector<Ring> up = between_rings(one.views, 2, Degrees(10));
    REQUIRE(up.size() == 1);
    CHECK(up[0].theta.value == Approx(20));
    CHECK(up[0].phi_offset.value == Approx(10));
    CHECK(between_rings(one.lights, 2, Degrees(0))[0].theta.value == Approx(5));
}

TEST_CASE("heldout_sampling: a small set between the samples, numbered from 0") {
    const Sampling s = load_sampling("tensortextures-777");
    const Sampling h = heldout_sampling(s);
    CHECK(h.name == "heldout");
    CHECK(h.views.size() == 12);  // 5 rings of 3, evenly thinned
    CHECK(h.lights.size() == 6);  // 3 rings of 2
    for (const auto* set : {&h.views, &h.lights})
        for (size_t i = 0; i < set->size(); ++i) CHECK((*set)[i].id == int(i));
    // Every held-out direction lies off the sampled rings.
    for (const auto& [held, sampled] :
         {std::pair{&h.views, &s.views}, std::pair{&h.lights, &s.lights}})
        for (const auto& d : *held)
            for (const auto& x : *sampled)
                CHECK(d.direction.angle_to(x.direction).degrees().value > 5.0);
}

TEST_CASE("sampling: ring counts and totals are bounded before anything is allocated") {
    auto bad = [](const std::string& text) {
        try {
            parse_sampling_yaml(text, "s.yaml");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    CHECK(
        bad("views: [{theta_deg: 30, count: 1000000000}]\nlights: [{theta_deg: 45, count: 4}]\n") ==
        "s.yaml:1: key 'views[0].count': 1000000000 is more than 3600 directions in a ring");
    CHECK(bad("views: [{theta_deg: 30, count: 3000}, {theta_deg: 40, count: 3000}]\n"
              "lights: [{theta_deg: 45, count: 4}]\n") ==
          "s.yaml:1: key 'views[1].count': the rings of 'views' hold 6000 directions so far; at "
          "most 4096");
    CHECK(bad("views: [{theta_deg: 30, count: 4, phi_offset_deg: 1e300}]\n"
              "lights: [{theta_deg: 45, count: 4}]\n") ==
          "s.yaml:1: key 'views[0].phi_offset_deg': 1e+300 is outside [-360, 360]");
    CHECK(bad("views: [{theta_deg: 30, count: 2048}]\nlights: [{theta_deg: 45, count: 2048}]\n")
              .find("is more than 1048576 pairs") != std::string::npos);
    CHECK_THROWS_AS(make_ring_sampling("x", {{Degrees(30), 5000, Degrees(0)}}, {}), InputError);
}
