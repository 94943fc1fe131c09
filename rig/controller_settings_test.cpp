#include "rig/controller_settings.h"

#include <catch2/catch.hpp>

#include "core/error.h"

using namespace btf;

namespace {

std::map<int, std::string> reported(const std::vector<ExpectedSetting>& e) {
    std::map<int, std::string> r;
    for (const auto& s : e) r[s.number] = std::to_string(s.value);
    return r;
}

const ExpectedSetting& find(const std::vector<ExpectedSetting>& e, int n) {
    for (const auto& s : e)
        if (s.number == n) return s;
    FAIL("no $" << n);
    return e.front();
}

}  // namespace

TEST_CASE("controller_settings: arm4's board homes every axis toward its minimum") {
    RigModel rig = load_rig("arm4");
    auto e = controller_settings(rig, "main");
    CHECK(find(e, 20).value == 1);       // soft limits
    CHECK(find(e, 22).value == 1);       // homing
    CHECK(find(e, 22).mask == 1);        // grblHAL's $22 is a mask: only bit 0 is ours
    CHECK(find(e, 23).value == 0b1111);  // X Y Z A toward min
    CHECK(find(e, 27).value == 1);       // pull-off
    CHECK(find(e, 130).value == 720);    // turntable travel
    CHECK(find(e, 103).axis == "light_tilt");
    CHECK(compare_settings(e, reported(e)).empty());
    CHECK_THROWS_AS(controller_settings(rig, "nope"), InputError);
}

TEST_CASE("compare_settings: masks, missing settings and grblHAL homing cycles") {
    RigModel rig = load_rig("arm4");
    auto e = controller_settings(rig, "main");
    auto r = reported(e);
    r.insert_or_assign(
        22, std::string("13"));  // grblHAL: enabled plus option bits the rig does not own
    r.insert_or_assign(23, std::string("31"));  // a fifth axis' bit set too
    CHECK(compare_settings(e, r).empty());

    r.insert_or_assign(23, std::string("0"));  // homes toward max: every switch at the wrong end
    auto m = compare_settings(e, r);
    REQUIRE(m.size() == 1);
    CHECK(m[0].expected.number == 23);
    CHECK(setting_line(m[0]) == "$23=15");
    r.insert_or_assign(23, std::string("16"));  // keeps the bit of the axis the rig does not use
    CHECK(setting_line(compare_settings(e, r).at(0)) == "$23=31");
    r.insert_or_assign(23, std::string("15"));

    r.erase(103);
    m = compare_settings(e, r);
    REQUIRE(m.size() == 1);
    CHECK(!m[0].reported);
    CHECK_THAT(m[0].describe(), Catch::Contains("not reported"));
    r.insert_or_assign(103, std::string("80"));

    // grblHAL's default cycles ($44=4 Z, $45=3 X Y, $46=0) never home A.
    r.insert({{44, "4"}, {45, "3"}, {46, "0"}, {47, "0"}, {48, "0"}, {49, "0"}});
    m = compare_settings(e, r);
    REQUIRE(m.size() == 1);
    CHECK_THAT(m[0].describe(),
               Catch::Contains("light_tilt") && Catch::Contains("no homing cycle"));
    CHECK(setting_line(m[0]) == "$46=8");
    r.insert_or_assign(46, std::string("8"));
    CHECK(compare_settings(e, r).empty());
}

TEST_CASE("machine_mapping: GRBL's [-travel, 0] whichever way an axis homes") {
    AxisSpec tilt;
    tilt.min_deg = 0, tilt.max_deg = 80, tilt.letter = 'Y';
    HomingSetup h;
    h.enabled = true;

    tilt.home_deg = 0;  // home: min, $23 bit set
    h.toward_min_mask = 0b10;
    MachineMapping m = machine_mapping(tilt, h);
    CHECK(m.machine_min == -80);
    CHECK(m.machine_max == 0);
    CHECK(m.to_rig(-80 + 1) == 1);  // after $H: -travel + pull-off

    tilt.home_deg = 80;  // home: max, $23 bit clear
    h.toward_min_mask = 0;
    m = machine_mapping(tilt, h);
    CHECK(m.machine_min == -80);
    CHECK(m.machine_max == 0);
    CHECK(m.to_rig(-1) == 79);  // after $H: -pull-off

    h.enabled = false;  // no homing: machine 0 is where it powered up, the home
    tilt.home_deg = 30;
    m = machine_mapping(tilt, h);
    CHECK(m.to_machine(30) == 0);

    h.enabled = true;  // grblHAL "set machine origin to 0": 0 where the pull-off ends
    h.origin_at_switch = true;
    h.pulloff_deg = 1;
    h.toward_min_mask = 0b10;
    tilt.home_deg = 0;
    CHECK(machine_mapping(tilt, h).to_machine(1) == 0);
}

TEST_CASE("homing_setup reads $22, $23, $27 and grblHAL's cycles") {
    std::map<int, std::string> r{{22, "9"}, {23, "3"}, {27, "2.5"}};
    HomingSetup h = homing_setup(r, {});
    CHECK(h.enabled);
    CHECK(h.toward_min_mask == 3);
    CHECK(h.pulloff_deg == 2.5);
    CHECK(!h.origin_at_switch);  // bit 3 means it only on grblHAL (which has $44)
    CHECK(!h.cycles_mask);
    r.insert({{44, "4"}, {45, "3"}});
    h = homing_setup(r, {});
    CHECK(h.origin_at_switch);
    CHECK(*h.cycles_mask == 7);
}

TEST_CASE("rig files: home min|max, and soft limits need an end") {
    std::string yaml(builtin_rig_yaml("arm4"));
    RigModel rig = load_rig("arm4");
    CHECK(rig.axis(Axis::CameraTilt).homes_to_min());
    CHECK(rig.controllers[0].soft_limits);
    auto with = [&](const std::string& from, const std::string& to) {
        std::string y = yaml;
        auto at = y.find(from);
        REQUIRE(at != std::string::npos);
        y.replace(at, from.size(), to);
        return rig_from_yaml(YAML::Load(y), "rig.yaml", "");
    };
    CHECK(with("home: min, controller: main, letter: Y", "home: max, controller: main, letter: Y")
              .axis(Axis::CameraTilt)
              .homes_to_max());
    CHECK_THROWS_WITH(
        with("home: min, controller: main, letter: Y", "home: 40, controller: main, letter: Y"),
        Catch::Contains("camera_tilt.home") && Catch::Contains("soft limits"));
    CHECK_THROWS_WITH(with("homing: true", "homing: false"),
                      Catch::Contains("soft_limits") && Catch::Contains("need homing"));
    // Without soft limits a home part-way along the range is allowed.
    std::string y = yaml;
    y.replace(y.find("soft_limits: true"), 17, "soft_limits: false");
    y.replace(y.find("home: min, controller: main, letter: Y"), 9, "home: 40");
    CHECK(rig_from_yaml(YAML::Load(y), "rig.yaml", "").axis(Axis::CameraTilt).home_deg == 40);
    CHECK(rig_from_yaml(YAML::Load(rig_to_yaml(rig)), "x", "") == rig);
}
