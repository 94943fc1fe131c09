#include "rig/schedule_check.h"

#include <fmt/format.h>
#include <unistd.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

Schedule small_plan() {
    Sampling s =
        make_ring_sampling("check", {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(0)}},
                           {{Degrees(45), 4, Degrees(45)}});
    return plan_schedule(load_rig("arm4"), s);
}

}  // namespace

TEST_CASE("schedule check: a planned schedule is consistent") {
    Schedule s = small_plan();
    REQUIRE(s.steps.size() > 10);
    CHECK(schedule_problems(s).empty());
    CHECK_NOTHROW(check_schedule(s, "schedule.yaml"));
}

TEST_CASE("schedule check: a step within the limits that points elsewhere than its pair") {
    Schedule s = small_plan();
    // The light tilted to 10 degrees for a 45-degree pair: inside every limit.
    s.steps[3].axes[Axis::LightTilt] = 10;
    auto problems = schedule_problems(s);
    REQUIRE(problems.size() == 1);
    CHECK_THAT(problems[0], Catch::StartsWith(fmt::format("steps[3] (view {}, light {})",
                                                          s.steps[3].view, s.steps[3].light)) &&
                                Catch::Contains("point the light at theta=10.00") &&
                                Catch::Contains("35.00 deg from its pair's theta=45.00"));
    // The camera too.
    s.steps[5].axes[Axis::CameraTilt] += 2;
    CHECK(schedule_problems(s).size() == 2);
    CHECK_THROWS_WITH(check_schedule(s, "sched.yaml"), Catch::StartsWith("sched.yaml: steps[3]") &&
                                                           Catch::Contains("(and 1 more)") &&
                                                           Catch::Contains("btf plan"));
}

TEST_CASE("schedule check: a step that drives camera and light onto each other") {
    Schedule s = small_plan();
    ScheduleStep& st = s.steps[2];
    st.axes[Axis::LightTilt] = st.axes[Axis::CameraTilt];
    st.axes[Axis::LightAzimuth] = 0;  // the camera's world azimuth
    auto problems = schedule_problems(s);
    REQUIRE_FALSE(problems.empty());
    CHECK_THAT(problems.back(),
               Catch::StartsWith("steps[2]") && Catch::Contains("minimum separation"));
}

TEST_CASE("schedule check: a tampered schedule.yaml is refused naming the file and the step") {
    Schedule s = small_plan();
    fs::path p = fs::temp_directory_path() / ("btf-check-" + std::to_string(::getpid()) + ".yaml");
    write_schedule(p, s);
    std::stringstream text;
    text << std::ifstream(p).rdbuf();
    // Rewrite the light tilt of the 4th step (line order = step order).
    std::string yaml = text.str();
    size_t at = yaml.find("steps:\n");
    for (int i = 0; i < 4; ++i) at = yaml.find("\n  - {view:", at + 1);
    size_t tilt = yaml.find("light_tilt: ", at) + 12;
    yaml.replace(tilt, yaml.find('}', tilt) - tilt, "10");
    std::ofstream(p) << yaml;
    Schedule tampered = read_schedule(p);  // every value is within its limits
    CHECK_THROWS_WITH(
        check_schedule(tampered, p.string()),
        Catch::StartsWith(p.string() + ": steps[3]") && Catch::Contains("theta=10.00"));
    fs::remove(p);
}
