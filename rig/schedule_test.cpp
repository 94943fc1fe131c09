#include "rig/schedule.h"

#include <catch2/catch.hpp>

#include <cctype>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/error.h"

using namespace btf;

namespace {

Sampling small_sampling() {
    return parse_sampling_yaml(
        "name: small\n"
        "views: [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 4}, {theta_deg: 60, count: 4}]\n"
        "lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 4}]\n",
        "small.yaml");
}

// Every pair exactly once (scheduled or excluded); each move as the motion model says.
void check_schedule(const Schedule& s) {
    std::set<std::pair<int, int>> seen;
    for (const auto& st : s.steps) CHECK(seen.insert({st.view, st.light}).second);
    for (const auto& e : s.excluded) CHECK(seen.insert({e.view, e.light}).second);
    CHECK(seen.size() == s.sampling.pair_count());

    AxisPositions at = home_positions(s.rig);
    double moves = 0;
    for (const auto& st : s.steps) {
        CHECK(st.move_s == move_time(s.rig, at, st.axes));
        ViewLight vl = forward_kinematics(s.rig, st.axes);
        CHECK(vl.view.angle_to(s.sampling.views[st.view].direction).value < 1e-9);
        CHECK(vl.light.angle_to(s.sampling.lights[st.light].direction).value < 1e-9);
        for (Axis a : kAllAxes) CHECK(s.rig.axis(a).contains(st.axes[a]));
        moves += st.move_s;
        at = st.axes;
    }
    CHECK(s.moves_s == Approx(moves));
    CHECK(s.total_s ==
          Approx(moves + double(s.steps.size()) * (s.rig.settle_s + s.rig.exposure_s)));
}

}  // namespace

TEST_CASE("plan_schedule on the default: every feasible pair once, optimized far below naive") {
    RigModel rig = load_rig("arm4");
    Sampling sampling = load_sampling("tensortextures-777");
    Schedule opt = plan_schedule(rig, sampling);
    PlanOptions naive_options;
    naive_options.order = PlanOrder::Naive;
    Schedule naive = plan_schedule(rig, sampling, naive_options);
    CHECK(opt.steps.size() == 768);
    CHECK(opt.excluded.size() == 9);
    CHECK(opt.order == "optimized");
    check_schedule(opt);
    check_schedule(naive);
    CHECK(naive.order == "naive");
    // Naive: views by id, then lights by id.
    for (size_t k = 1; k < naive.steps.size(); ++k) {
        const auto &a = naive.steps[k - 1], &b = naive.steps[k];
        CHECK((a.view < b.view || (a.view == b.view && a.light < b.light)));
    }
    INFO("optimized " << opt.moves_s << " s, naive " << naive.moves_s << " s");
    CHECK(opt.moves_s < 0.6 * naive.moves_s);
    CHECK(opt.total_s < naive.total_s);
}

TEST_CASE("plan_schedule is deterministic and reports excluded pairs") {
    RigModel rig = load_rig("arm4");
    rig.min_separation_deg = 20;
    Schedule a = plan_schedule(rig, small_sampling());
    Schedule b = plan_schedule(rig, small_sampling());
    CHECK(schedule_to_yaml(a) == schedule_to_yaml(b));
    check_schedule(a);
    // (0, 0) is 0 deg apart; views at 30 and 60 deg are 15 deg from the lights at 45 deg on
    // the same azimuth (4 + 4 pairs).
    CHECK(a.excluded.size() == 9);
    for (const auto& e : a.excluded)
        CHECK_THAT(e.reason, Catch::Contains("minimum separation of 20 deg"));
}

TEST_CASE("schedule.yaml round-trips through write_schedule and read_schedule") {
    Schedule s = plan_schedule(load_rig("arm4"), small_sampling());
    auto path = std::filesystem::temp_directory_path() / "btf_schedule_test.yaml";
    write_schedule(path, s);
    Schedule r = read_schedule(path);
    CHECK(schedule_to_yaml(r) == schedule_to_yaml(s));
    REQUIRE(r.steps.size() == s.steps.size());
    // The file holds angles to 1e-6 degree and times to the millisecond.
    const double slack = 5e-4 * double(s.steps.size());
    for (size_t k = 0; k < s.steps.size(); ++k) {
        CHECK(r.steps[k].view == s.steps[k].view);
        for (Axis a : kAllAxes)
            CHECK(r.steps[k].axes[a] == Approx(s.steps[k].axes[a]).margin(5e-7));
        CHECK(r.steps[k].move_s == Approx(s.steps[k].move_s).margin(5e-4));
        CHECK(r.steps[k].t_s == Approx(s.steps[k].t_s).margin(slack));
    }
    CHECK(r.moves_s == Approx(s.moves_s).margin(slack));
    CHECK(r.total_s == Approx(s.total_s).margin(slack));
    CHECK(r.steps.back().t_s == Approx(r.total_s).margin(1e-9));
    CHECK(r.sampling.name == "small");
    CHECK(r.rig.controllers.size() == 1);
    CHECK(r.rig.axis(Axis::LightTilt).letter == 'A');

    std::ifstream in(path);
    std::stringstream text;
    text << in.rdbuf();
    for (const char* key : {"format: btfkit.schedule/1", "sampling:\n  name:",
                            "  views:\n    - {id: 0, theta_deg:", "rig:\n  name:",
                            "  axes:\n    turntable: {min: -360, max: 360, max_rate_deg_per_min: "
                            "3600, accel_deg_per_s2: 90, home: min",
                            "steps:\n  - {view: ", "axes: {turntable: ",
                            "excluded:\n  - {view: 0, light: 0, reason: ", "estimate: {moves_s: "})
        CHECK_THAT(text.str(), Catch::Contains(key));
    std::filesystem::remove(path);
}

TEST_CASE(
    "schedule.yaml rounds times to the millisecond, angles to 1e-6 degree, and "
    "records each step's cumulative time") {
    Schedule s = plan_schedule(load_rig("arm4"), small_sampling());
    const std::string text = schedule_to_yaml(s);
    // No number in the file has more than six decimals; times have at most three.
    for (size_t dot = text.find('.'); dot != std::string::npos; dot = text.find('.', dot + 1)) {
        size_t digits = 0;
        while (std::isdigit(static_cast<unsigned char>(text[dot + 1 + digits]))) ++digits;
        CHECK(digits <= 6);
    }
    for (const char* key : {"move_s: ", "t_s: ", "moves_s: ", "total_s: "})
        for (size_t at = text.find(key); at != std::string::npos; at = text.find(key, at + 1)) {
            const std::string value = text.substr(at + std::strlen(key), 12);
            const size_t dot = value.find('.');
            if (dot == std::string::npos || dot > value.find_first_of(",}")) continue;
            CHECK(value.find_first_of(",}") - dot - 1 <= 3);
        }
    const Schedule r = parse_schedule_yaml(text, "s.yaml");
    double t = 0;
    for (const ScheduleStep& st : r.steps) {
        t += st.move_s + r.rig.capture_s();
        CHECK(st.t_s == Approx(t).margin(1e-3));
    }

    // A schedule written before t_s existed still reads, with t_s computed.
    std::string old = text;
    for (size_t at = old.find(", t_s: "); at != std::string::npos; at = old.find(", t_s: "))
        old.erase(at, old.find('}', at) - at);
    REQUIRE(old.find("t_s:") == std::string::npos);
    const Schedule o = parse_schedule_yaml(old, "old.yaml");
    CHECK(o.steps.back().t_s == Approx(r.steps.back().t_s).margin(1e-3));

    // A t_s that does not add up is an error naming the step.
    std::string bad = text;
    const size_t at = bad.find("t_s: ") + 5;
    bad.replace(at, bad.find('}', at) - at, "99999");
    CHECK_THROWS_WITH(parse_schedule_yaml(bad, "s.yaml"),
                      Catch::Contains("key 'steps[0].t_s': 99999 but the steps up to here take"));
}

TEST_CASE("read_schedule is strict") {
    Schedule s = plan_schedule(load_rig("arm4"), small_sampling());
    std::string good = schedule_to_yaml(s);
    auto fails = [&](const std::string& from, const std::string& to) {
        std::string text = good;
        auto pos = text.find(from);
        REQUIRE(pos != std::string::npos);
        text.replace(pos, from.size(), to);
        try {
            parse_schedule_yaml(text, "s.yaml");
        } catch (const InputError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    CHECK(fails("format: btfkit.schedule/1", "format: btfkit.schedule/2") ==
          "s.yaml:1: key 'format': 'btfkit.schedule/2' is not btfkit.schedule/1");
    CHECK_THAT(fails("estimate: {", "estimate: {colour: 1, "),
               Catch::Contains("unknown key 'estimate.colour'"));
    CHECK_THAT(fails("move_s: ", "move: "),
               Catch::Contains("key 'steps[0].move_s': missing required key"));
    CHECK_THAT(fails("light_tilt: 45}", "light_tilt: 95}"),
               Catch::Contains("key 'steps[") &&
                   Catch::Contains(".axes.light_tilt': 95 is outside the rig's limits [0, 85]"));
    CHECK_THAT(fails("{id: 1, theta_deg:", "{id: 2, theta_deg:"),
               Catch::Contains("key 'sampling.views[1].id': expected id 1"));
    CHECK_THAT(fails("estimate: {moves_s: ", "estimate: {moves_s: 1"),
               Catch::Contains("differs from the steps' sum"));
    CHECK_THAT(
        fails("max_rate_deg_per_min: 3600", "max_rate_deg_per_min: 0"),
        Catch::Contains("key 'rig.axes.turntable.max_rate_deg_per_min': 0 is outside [1, 1e+06]"));
    CHECK_THAT(fails("order: optimized", "order: random"),
               Catch::Contains("key 'order': 'random' is not an order"));

    // A pair listed twice.
    std::string first_step = good.substr(good.find("  - {view: ", good.find("steps:")));
    first_step = first_step.substr(0, first_step.find('\n') + 1);
    std::string dup = good;
    dup.insert(dup.find("excluded:"), first_step);
    CHECK_THROWS_WITH(parse_schedule_yaml(dup, "s.yaml"), Catch::Contains("appears twice"));
    CHECK_THROWS_AS(read_schedule("/nonexistent/schedule.yaml"), FileError);
}
