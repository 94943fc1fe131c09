#include "rig/grbl_protocol.h"

#include <catch2/catch.hpp>
#include <set>

using namespace btf;

TEST_CASE("grbl protocol: ok, error:N, ALARM:N") {
    CHECK(parse_ok("ok"));
    CHECK_FALSE(parse_ok("ok "));
    CHECK(parse_error("error:20") == 20);
    CHECK_FALSE(parse_error("error:"));
    CHECK_FALSE(parse_error("error:x"));
    CHECK(parse_alarm("ALARM:1") == 1);
    CHECK_FALSE(parse_alarm("ALARM:"));
    auto l = parse_grbl_line("error:9");
    CHECK(l.kind == GrblLineKind::Error);
    CHECK(l.code == 9);
    CHECK(parse_grbl_line("ALARM:3").kind == GrblLineKind::Alarm);
    CHECK(parse_grbl_line("").kind == GrblLineKind::Empty);
    CHECK(parse_grbl_line("\x7f\x13zz").kind == GrblLineKind::Unknown);
}

TEST_CASE("grbl protocol: status reports with every state and field") {
    auto s = parse_status_report(
        "<Hold:0|MPos:1.000,-2.500,3.125,90.000|Bf:15,128|Ln:99|FS:500,8000|Pn:XZP|"
        "WCO:0.000,1.000,2.000,0.000|Ov:100,50,120|A:SFM>");
    REQUIRE(s);
    CHECK(s->state == GrblState::Hold);
    CHECK(s->substate == 0);
    CHECK(s->mpos == std::vector<double>{1.0, -2.5, 3.125, 90.0});
    CHECK(s->wco == std::vector<double>{0, 1, 2, 0});
    CHECK(s->planner_free == 15);
    CHECK(s->rx_free == 128);
    CHECK(s->line_number == 99);
    CHECK(s->feed == 500);
    CHECK(s->spindle == 8000);
    CHECK(s->pins == "XZP");
    CHECK(s->overrides == std::vector<int>{100, 50, 120});
    CHECK(s->accessories == "SFM");
    CHECK(s->has_accessories);

    auto w = parse_status_report("<Door:2|WPos:0.000,0.000,0.000|F:250>");
    REQUIRE(w);
    CHECK(w->state == GrblState::Door);
    CHECK(w->substate == 2);
    CHECK(w->mpos.empty());
    CHECK(w->wpos.size() == 3);
    CHECK(w->feed == 250);
    CHECK_FALSE(w->spindle);

    for (auto [text, state] :
         std::vector<std::pair<std::string, GrblState>>{{"Idle", GrblState::Idle},
                                                        {"Run", GrblState::Run},
                                                        {"Jog", GrblState::Jog},
                                                        {"Alarm", GrblState::Alarm},
                                                        {"Check", GrblState::Check},
                                                        {"Home", GrblState::Home},
                                                        {"Sleep", GrblState::Sleep},
                                                        {"Tool", GrblState::Tool},
                                                        {"Hold:1", GrblState::Hold}}) {
        auto r = parse_status_report("<" + text + "|MPos:0.000,0.000,0.000|FS:0,0>");
        REQUIRE(r);
        CHECK(r->state == state);
    }
    // grblHAL extras are kept, not rejected.
    auto h = parse_status_report("<Idle|MPos:0.000,0.000,0.000|FS:0,0|WCS:G54|H:1,7>");
    REQUIRE(h);
    CHECK(h->extra.at("WCS") == "G54");
    CHECK(h->extra.at("H") == "1,7");

    // Malformed reports are not statuses (garbage on the line).
    CHECK_FALSE(parse_status_report("<Idle|MPos:1.0,abc|FS:0,0>"));
    CHECK_FALSE(parse_status_report("<Flying|MPos:0,0,0>"));
    CHECK_FALSE(parse_status_report("<Idle|FS:0,0>"));
    CHECK_FALSE(parse_status_report("<Idle|MPos:0,0,0"));
    CHECK_FALSE(parse_status_report("<Hold:x|MPos:0,0,0>"));
    // Counts beyond any int (a fuzzed report): not GRBL's, and nothing overflows.
    CHECK_FALSE(parse_status_report("<Idle|MPos:0,0,0|Bf:6.66667e+20,128>"));
    CHECK_FALSE(parse_status_report("<Idle|MPos:0,0,0|Ov:100,1e300,100>"));
    CHECK_FALSE(parse_status_report("<Idle|MPos:0,0,0|Ov:100,-5,100>"));
    CHECK_FALSE(parse_status_report("<Hold:99999999999|MPos:0,0,0>"));
    CHECK(grbl_state_name(GrblState::Home) == "Home");
}

TEST_CASE("grbl protocol: feedback, settings, banners, build options") {
    auto m = parse_feedback("[MSG:'$H'|'$X' to unlock]");
    REQUIRE(m);
    CHECK(m->tag == "MSG");
    CHECK(m->body == "'$H'|'$X' to unlock");
    auto gc = parse_grbl_line("[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]");
    CHECK(gc.kind == GrblLineKind::Feedback);
    CHECK(gc.feedback.tag == "GC");
    CHECK(gc.feedback.body == "G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0");

    auto s = parse_setting("$110=3600.000");
    REQUIRE(s);
    CHECK(s->number == 110);
    CHECK(s->number_value() == 3600.0);
    auto described = parse_setting("$0=10 (step pulse, usec)");
    REQUIRE(described);
    CHECK(described->value == "10");
    CHECK_FALSE(parse_setting("$H"));
    CHECK_FALSE(parse_setting("$x=1"));
    CHECK(parse_grbl_line("$22=1").kind == GrblLineKind::Setting);

    auto b = parse_banner("Grbl 1.1h ['$' for help]");
    REQUIRE(b);
    CHECK(b->firmware == "Grbl");
    CHECK(b->version == "1.1h");
    CHECK_FALSE(b->grblhal());
    auto hal = parse_grbl_line("GrblHAL 1.1f ['$' or '$HELP' for help]");
    CHECK(hal.kind == GrblLineKind::Banner);
    CHECK(hal.banner.grblhal());
    CHECK(hal.banner.version == "1.1f");
    CHECK_FALSE(parse_banner("Grbl is great"));

    auto o = parse_build_options("V,15,128");
    REQUIRE(o);
    CHECK(o->planner_blocks == 15);
    CHECK(o->rx_buffer_bytes == 128);
    auto oh = parse_build_options("VNMSL,35,1024,3,0");
    REQUIRE(oh);
    CHECK(oh->rx_buffer_bytes == 1024);
    CHECK(parse_build_options("VL")->codes == "VL");
}

TEST_CASE("grbl protocol: every GRBL 1.1 error and alarm code has its own text") {
    std::set<std::string> seen;
    for (int code : {1,  2,  3,  4,  5,  6,  7,  8,  9,  10, 11, 12, 13, 14, 15, 16, 17, 20,
                     21, 22, 23, 24, 25, 26, 27, 28, 29, 30, 31, 32, 33, 34, 35, 36, 37, 38}) {
        std::string t = grbl_error_text(code);
        CHECK(t.find("not a GRBL 1.1 code") == std::string::npos);
        CHECK(seen.insert(t).second);
    }
    CHECK(grbl_error_text(20).starts_with("Unsupported command"));
    CHECK(grbl_error_text(79).find("not a GRBL 1.1 code") != std::string::npos);
    for (int code = 1; code <= 9; ++code) {
        std::string t = grbl_alarm_text(code);
        CHECK(t.find("not a GRBL 1.1 code") == std::string::npos);
        CHECK(seen.insert(t).second);
    }
    CHECK(grbl_alarm_text(1).starts_with("Hard limit"));
    CHECK(grbl_alarm_text(10).find("not a GRBL 1.1 code") != std::string::npos);
    CHECK(grbl_alarm_loses_position(1));
    CHECK_FALSE(grbl_alarm_loses_position(2));
}
