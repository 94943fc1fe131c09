#include "rig/grbl_simulator.h"

#include <fmt/format.h>
#include <catch2/catch.hpp>
#include <chrono>
#include <map>
#include <thread>

#include "rig/grbl_streamer.h"
#include "rig/grbl_test_rig.h"
#include "rig/motion.h"
#include "rig/transport.h"

using namespace btf;
using namespace btf::test;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

// A raw protocol session with a simulator: the real transport and streamer, no controller.
struct Session {
    GrblSimulator sim;
    std::unique_ptr<Transport> link;
    GrblStreamer streamer;
    explicit Session(GrblSimulatorOptions o, StreamMode mode = StreamMode::SendAndWait)
        : sim(o),
          link(open_transport(sim.address(), 115200)),
          streamer(*link, {"sim", mode, 128, 2000ms}) {
        if (o.flavor == GrblFlavor::Grbl11) {
            // An Arduino resets as the port opens: its banner comes first.
            for (int i = 0; i < 20; ++i)
                if (link->read_line(200ms).line.starts_with("Grbl 1.1h")) break;
        } else {
            // grblHAL's boot output waits for its first client: read it out.
            while (link->read_line(150ms).status == ReadStatus::Line) {
            }
        }
        streamer.command("");  // in step: the blank line's ok
    }
    GrblStatus status() {
        long n = streamer.status_count();
        streamer.realtime('?');
        REQUIRE(streamer.pump(Clock::now() + 2s, [&] { return streamer.status_count() > n; }));
        return *streamer.last_status();
    }
};

int error_code_of(GrblStreamer& s, const std::string& line) {
    try {
        s.command(line);
    } catch (const GrblCommandError& e) {
        return e.code();
    }
    return 0;
}

}  // namespace

TEST_CASE("fault specs parse, and bad ones are input errors naming --fault") {
    auto f = parse_fault_spec(
        "error:match=G53,nth=2,code=22; stall:line=4,seconds=1.5;"
        "lose-steps:match=G0,axis=Y,deg=-0.25; drop:line=9");
    REQUIRE(f.size() == 4);
    CHECK(f[0].kind == GrblFault::Kind::Error);
    CHECK(f[0].match == "G53");
    CHECK(f[0].nth == 2);
    CHECK(f[0].code == 22);
    CHECK(f[1].kind == GrblFault::Kind::Stall);
    CHECK(f[1].line == 4);
    CHECK(f[1].seconds == 1.5);
    CHECK(f[2].axis == 'Y');
    CHECK(f[2].deg == -0.25);
    CHECK(f[3].kind == GrblFault::Kind::Drop);
    CHECK(parse_fault_spec("alarm:line=1")[0].code == 1);
    CHECK_THROWS_WITH(
        parse_fault_spec("explode:line=1"),
        Catch::StartsWith("fault: 'explode:line=1'") && Catch::Contains("unknown fault kind"));
    CHECK_THROWS_WITH(parse_fault_spec("error"), Catch::Contains("needs line=N or match=TEXT"));
    CHECK_THROWS_WITH(parse_fault_spec("stall:line=x"), Catch::Contains("needs a number"));
    CHECK_THROWS_WITH(parse_fault_spec("lose-steps:line=1"), Catch::Contains("needs deg=D"));
    CHECK_THROWS_WITH(parse_fault_spec("error:line=1,foo=2"), Catch::Contains("unknown key 'foo'"));
    CHECK_THROWS_WITH(parse_fault_spec("error:line=0"),
                      Catch::Contains("must be a whole number in [1, 1e+09]"));
    // Beyond int's range, not finite, or absurd: refused before any conversion.
    CHECK_THROWS_WITH(parse_fault_spec("alarm:line=1e300"),
                      Catch::Contains("must be a whole number in [1, 1e+09]"));
    CHECK_THROWS_WITH(parse_fault_spec("alarm:line=3,code=inf"), Catch::Contains("needs a number"));
    CHECK_THROWS_WITH(parse_fault_spec("stall:line=3,seconds=1e300"),
                      Catch::Contains("'seconds' must be in (0, 86400]"));
    CHECK_THROWS_WITH(parse_fault_spec("lose-steps:line=3,deg=1e300"),
                      Catch::Contains("'deg' must be in [-720, 720]"));
}

TEST_CASE("simulator speaks GRBL: settings, build info, error codes, alarm lock, $X") {
    Session s(arm4_board());
    GrblReply all = s.streamer.command("$$");
    std::map<int, std::string> settings;
    for (const auto& l : all.body)
        if (auto st = parse_setting(l)) settings[st->number] = st->value;
    CHECK(settings.at(22) == "69");         // grblHAL: enable, locked at power-up, $X unlocks
    CHECK(settings.at(100) == "80.00000");  // grblHAL prints steps with five decimals
    CHECK(settings.at(111) == "1200.000");
    CHECK(settings.at(123) == "40.000");
    CHECK(settings.at(130) == "720.000");
    CHECK(settings.count(104) == 0);  // a 4-axis board
    GrblReply info = s.streamer.command("$I");
    REQUIRE(info.body.size() >= 2);
    CHECK(info.body[1] == "[OPT:VNM+,100,1024,4,0]");  // grblHAL: 100 blocks, 1024 bytes

    // Power-up with homing enabled: G-code is locked out (error:9) until $H or $X.
    CHECK(s.status().state == GrblState::Alarm);
    CHECK(error_code_of(s.streamer, "G0 X1") == 9);
    GrblReply unlock = s.streamer.command("$X");
    REQUIRE(unlock.body.size() == 1);
    CHECK(unlock.body[0] == "[MSG:Caution: Unlocked]");
    CHECK(s.status().state == GrblState::Idle);

    CHECK(error_code_of(s.streamer, "G0 X") == 2);
    CHECK(error_code_of(s.streamer, "1G0") == 1);
    CHECK(error_code_of(s.streamer, "$Q") == 3);
    CHECK(error_code_of(s.streamer, "G2 X1") == 20);
    CHECK(error_code_of(s.streamer, "G0 B1") == 20);  // no B on this board
    CHECK(error_code_of(s.streamer, "G0 G1 X1") == 21);
    CHECK(error_code_of(s.streamer, "G1 X5") == 22);
    CHECK(error_code_of(s.streamer, "G0 X1 X2") == 25);
    CHECK(error_code_of(s.streamer, "G4") == 28);
    CHECK(error_code_of(s.streamer, "G0 X1 (comment) ; more") == 0);
    s.streamer.command("G91");
    GrblReply gc = s.streamer.command("$G");
    REQUIRE(gc.body.size() == 1);
    CHECK(gc.body[0].find("G91") != std::string::npos);
}

TEST_CASE("simulator motion: G91 G1 F timing follows the trapezoid, status shows Run then Idle") {
    GrblSimulatorOptions o = arm4_board();
    o.homing_enabled = false;
    Session s(o);
    CHECK(s.status().state == GrblState::Idle);
    s.streamer.command("G91");
    auto start = Clock::now();
    s.streamer.command("G1 X40 F1200");  // 20 deg/s, accel 90
    auto mid = s.status();
    CHECK(mid.state == GrblState::Run);
    s.streamer.command("G4 P0", 5000ms);
    double measured = std::chrono::duration<double>(Clock::now() - start).count();
    double model = trapezoid_profile(40, 20, 90).duration() / kTimeScale;
    CHECK(measured >= model * 0.99);
    CHECK(measured <= model * 1.03 + kLinkSlack_s);
    auto end = s.status();
    CHECK(end.state == GrblState::Idle);
    CHECK(end.mpos[0] == Approx(40).margin(1e-3));
    s.streamer.command("G1 X-10");  // relative again, feed is modal
    s.streamer.command("G4 P0", 5000ms);
    CHECK(s.status().mpos[0] == Approx(30).margin(1e-3));

    // Coolant appears in the next report's accessories.
    s.streamer.command("M8");
    auto cool = s.status();
    CHECK(cool.has_accessories);
    CHECK(cool.accessories == "F");
    s.streamer.command("M9");
}

TEST_CASE("simulator homing: finds the switches, or fails with ALARM:9 when they are too far") {
    GrblSimulatorOptions o = arm4_board();
    Session s(o);
    s.streamer.command("$H", 5000ms);
    auto st = s.status();
    CHECK(st.state == GrblState::Idle);
    // arm4 homes every axis toward its minimum: machine -travel + pull-off (1), not 0.
    CHECK(st.mpos == std::vector<double>{-719, -79, -359, -84});

    GrblSimulatorOptions far = arm4_board();
    far.axes[1].start_offset_deg = 500;  // 1.5 x travel (80) is the search distance
    Session f(far);
    CHECK_THROWS_WITH(f.streamer.command("$H", 5000ms),
                      Catch::Contains("ALARM:9 (Homing fail: could not find the limit switch"));
}

TEST_CASE("streamer: character counting fills the receive buffer and never overflows it") {
    GrblSimulatorOptions o = arm4_board();
    o.homing_enabled = false;
    o.rx_buffer_bytes = 64;
    o.planner_blocks = 3;  // a full planner stops the controller reading: bytes pile up
    o.time_scale = 400;
    std::vector<std::string> lines;
    for (int i = 1; i <= 40; ++i)
        lines.push_back(fmt::format("G1 X{}.500 Y{}.250 F6000", i, i % 7));
    {
        Session s(o, StreamMode::CharacterCounting);
        s.streamer.set_rx_buffer_bytes(64);
        s.streamer.stream(lines);
        s.streamer.command("G4 P0", 5000ms);
        auto st = s.status();
        CHECK(st.mpos[0] == Approx(40.5).margin(1e-3));
        CHECK(st.mpos[1] == Approx(40 % 7 + 0.25).margin(1e-3));
        CHECK(s.sim.lines_received() == 41);
    }
    {
        // The same lines written blindly overflow the 64-byte buffer: lines are lost.
        Session s(o);
        std::string all;
        for (const auto& l : lines) all += l + "\n";
        s.link->write(all);
        int replies = 0;
        for (;;) {
            auto r = s.link->read_line(300ms);
            if (r.status != ReadStatus::Line) break;
            if (r.line == "ok" || r.line.starts_with("error:")) ++replies;
        }
        CHECK(replies < 40);
    }
}

TEST_CASE("streamer: an error stops the stream — grblHAL's latch rejects what was in flight") {
    std::vector<std::string> lines = {"G0 X1", "G0 Q5", "G0 X2", "G0 X3", "G0 X4"};
    SECTION("grblHAL latches the error") {
        GrblSimulatorOptions o = arm4_board();
        o.homing_enabled = false;
        Session s(o, StreamMode::CharacterCounting);
        CHECK_THROWS_WITH(
            s.streamer.stream(lines),
            Catch::Contains("'G0 Q5' rejected: error:20") &&
                Catch::Contains("3 later line(s) were already sent: 3 rejected, 0 accepted"));
        s.streamer.command("G4 P0", 5000ms);  // the latch was cleared: lines run again
        CHECK(s.status().mpos[0] == Approx(1).margin(1e-3));
    }
    SECTION("GRBL 1.1 runs the lines after the bad one") {
        GrblSimulatorOptions o = arm4_board();
        o.homing_enabled = false;
        o.flavor = GrblFlavor::Grbl11;
        Session s(o, StreamMode::CharacterCounting);
        CHECK_THROWS_WITH(
            s.streamer.stream(lines),
            Catch::Contains("3 later line(s) were already sent: 0 rejected, 3 accepted"));
        s.streamer.command("G4 P0", 5000ms);
        CHECK(s.status().mpos[0] == Approx(4).margin(1e-3));
    }
    SECTION("send-and-wait sends nothing after the bad line") {
        GrblSimulatorOptions o = arm4_board();
        o.homing_enabled = false;
        o.flavor = GrblFlavor::Grbl11;
        Session s(o);
        CHECK_THROWS_WITH(s.streamer.stream(lines), Catch::EndsWith("in block)"));
        CHECK(s.sim.lines_received() == 2);
    }
}

TEST_CASE("streamer: a reset nobody asked for is an explained link error") {
    GrblSimulatorOptions o = arm4_board();
    o.flavor = GrblFlavor::Grbl11;
    Session s(o);
    s.link->write("\x18");  // as if the board rebooted
    try {
        s.streamer.command("$$");
        FAIL("no error");
    } catch (const GrblLinkError& e) {
        CHECK(e.kind() == GrblLinkError::Kind::Reset);
        CHECK_THAT(e.what(), Catch::Contains("reset unexpectedly ('Grbl 1.1h ['$' for help]')"));
    }
}
