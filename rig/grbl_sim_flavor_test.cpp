// The simulated board against what GRBL 1.1h and grblHAL really do, line by line over a real
// pty or TCP connection: banners and connects, $I/$#/$G, status fields, soft limits and the
// critical lock, jogging, $N= settings, homing cycles, M-codes, the error latch, the pendant.
#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <chrono>
#include <thread>

#include "rig/grbl_controller.h"
#include "rig/grbl_sim_test_client.h"
#include "rig/grbl_simulator.h"
#include "rig/grbl_test_rig.h"

using namespace btf;
using namespace btf::test;
using namespace std::chrono_literals;

namespace {

constexpr GrblFlavor kGrbl = GrblFlavor::Grbl11;
constexpr GrblFlavor kHal = GrblFlavor::GrblHal;

/// arm4's board "main" (homing toward every minimum, soft limits on), as `flavor`, on a pty
/// or over TCP.
GrblSimulatorOptions board(GrblFlavor flavor, bool tcp = false, double time_scale = 40) {
    GrblSimulatorOptions o = arm4_board(!tcp, tcp);
    o.flavor = flavor;
    o.time_scale = time_scale;
    return o;
}

bool is_banner(const std::string& l) {
    return l.starts_with("Grbl 1.1h") || l.starts_with("GrblHAL 1.1f");
}

/// The last of `v`, or "" (not undefined) when nothing came.
std::string last(const std::vector<std::string>& v) {
    return v.empty() ? std::string() : v.back();
}

/// Reads until the board has been quiet for a moment.
std::vector<std::string> drain(RawClient& c) {
    std::vector<std::string> got;
    while (!c.silent(150ms, &got)) {
    }
    return got;
}

/// A client that has seen the board come up: GRBL's reset-on-open banner read, grblHAL woken
/// with a blank line.
RawClient client(const GrblSimulator& sim, GrblFlavor flavor) {
    RawClient c(sim.address());
    if (flavor == kGrbl) {
        c.until(is_banner);
        if (sim.state() == GrblState::Alarm) c.next();  // the unlock hint
    } else {
        drain(c);
        c.line("");
        REQUIRE(last(c.until([](const std::string& l) { return l == "ok"; })) == "ok");
    }
    return c;
}

std::vector<std::string> lines_of(std::vector<std::string> v, const std::string& prefix) {
    std::erase_if(v, [&](const std::string& l) { return !l.starts_with(prefix); });
    return v;
}

const std::string kHomed = "MPos:-719.000,-79.000,-359.000,-84.000";

}  // namespace

TEST_CASE("flavours on connect: GRBL resets as its port opens, grblHAL's TCP stays silent") {
    SECTION("GRBL 1.1 on a pty: banner and lock at every open, position back to 0") {
        GrblSimulator sim(board(kGrbl));
        {
            RawClient c(sim.address());
            auto boot = c.until(is_banner);
            REQUIRE_FALSE(boot.empty());
            CHECK(boot.back() == "Grbl 1.1h ['$' for help]");
            CHECK(c.next() == "[MSG:'$H'|'$X' to unlock]");
            CHECK(c.reply("$X") == std::vector<std::string>{"[MSG:Caution: Unlocked]", "ok"});
            CHECK(c.answer("G53 G0 X-10") == "ok");
            CHECK(c.wait_state("Idle").find("MPos:-10.000,") != std::string::npos);
        }
        RawClient d(sim.address());  // opened again: the Arduino resets
        CHECK(last(d.until(is_banner)) == "Grbl 1.1h ['$' for help]");
        CHECK(d.next() == "[MSG:'$H'|'$X' to unlock]");
        CHECK(d.status().starts_with("<Alarm|MPos:0.000,0.000,0.000,0.000|"));
    }
    SECTION("GRBL 1.1 over TCP (a serial bridge): the same reset on connect") {
        GrblSimulator sim(board(kGrbl, true));
        RawClient c(sim.tcp_address());
        CHECK(last(c.until(is_banner)) == "Grbl 1.1h ['$' for help]");
    }
    SECTION("grblHAL over TCP: no banner on connect, one on reset, none on reconnect") {
        GrblSimulator sim(board(kHal, true));
        {
            RawClient c(sim.tcp_address());
            CHECK(c.silent(300ms));  // it booted before anyone listened
            CHECK(c.answer("") == "ok");
            c.send("\x18");
            CHECK(c.next() == "");
            CHECK(c.next() == "GrblHAL 1.1f ['$' or '$HELP' for help]");
            CHECK(c.next() == "[MSG:'$H'|'$X' to unlock]");
        }
        RawClient d(sim.tcp_address());
        CHECK(d.silent(300ms));
        CHECK(d.status().starts_with("<Alarm|"));
    }
    SECTION("the driver connects to both") {
        for (bool tcp : {false, true}) {
            GrblFlavor f = tcp ? kHal : kGrbl;
            GrblSimulator sim(board(f, tcp));
            GrblController ctl(arm4_controller(sim.address()));
            ctl.connect();
            REQUIRE(ctl.banner());
            CHECK(ctl.banner()->grblhal() == tcp);
            CHECK(ctl.state() == ControllerState::Alarm);
        }
    }
}

TEST_CASE("$I, $# and $G as each firmware prints them") {
    SECTION("GRBL 1.1h") {
        GrblSimulator sim(board(kGrbl));
        RawClient c = client(sim, kGrbl);
        CHECK(c.reply("$I") ==
              std::vector<std::string>{"[VER:1.1h.20190825:]", "[OPT:V,15,128]", "ok"});
        std::string z = "0.000,0.000,0.000,0.000";
        std::vector<std::string> ngc;
        for (const char* g : {"G54", "G55", "G56", "G57", "G58", "G59", "G28", "G30", "G92"})
            ngc.push_back(fmt::format("[{}:{}]", g, z));
        ngc.push_back("[TLO:0.000]");
        ngc.push_back(fmt::format("[PRB:{}:0]", z));
        ngc.push_back("ok");
        CHECK(c.reply("$#") == ngc);
        CHECK(c.reply("$G").front() == "[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]");
        CHECK(c.reply("$").front() ==
              "[HLP:$$ $# $G $I $N $x=val $Nx=line $J=line $SLP $C $X $H ~ ! ? ctrl-x]");
        CHECK(c.reply("$N") == std::vector<std::string>{"$N0=", "$N1=", "ok"});
    }
    SECTION("grblHAL") {
        GrblSimulator sim(board(kHal, true));
        RawClient c = client(sim, kHal);
        CHECK(c.reply("$I") ==
              std::vector<std::string>{"[VER:1.1f.20260817:]", "[OPT:VNM+,100,1024,4,0]",
                                       "[AXS:4:XYZA]", "[NEWOPT:ENUMS,RT+,HOME,TC,SED]",
                                       "[FIRMWARE:grblHAL]", "[SIGNALS:D]", "[NVS STORAGE:*EEPROM]",
                                       "[DRIVER:btfkit simulator]", "ok"});
        auto ngc = c.reply("$#");
        REQUIRE(ngc.size() == 16);
        CHECK(ngc[6] == "[G59.1:0.000,0.000,0.000,0.000]");
        CHECK(ngc[12] == "[HOME:0.000,0.000,0.000,0.000:0]");
        CHECK(ngc[13] == "[TLO:0.000,0.000,0.000,0.000]");
        CHECK(ngc[14] == "[PRB:0.000,0.000,0.000,0.000:0]");
        REQUIRE(c.answer("$H", 5000ms) == "ok");
        CHECK(c.reply("$#")[12] == "[HOME:-719.000,-79.000,-359.000,-84.000:15]");
        CHECK(c.reply("$G").front() ==
              "[GC:G0 G54 G17 G21 G90 G94 G40 G49 G98 G50 M5 M9 T0 F0 S0.]");
    }
}

TEST_CASE("status reports: GRBL's $10 fields and refresh counters, grblHAL's Bf, A and H") {
    SECTION("GRBL 1.1h") {
        GrblSimulatorOptions o = board(kGrbl);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, kGrbl);
        std::string z = "0.000,0.000,0.000,0.000";
        // After a reset: WCO in the first report, the overrides in the next, then every 10th.
        std::vector<std::string> r;
        for (int i = 0; i < 12; ++i) r.push_back(c.status());
        CHECK(r[0] == fmt::format("<Idle|MPos:{}|FS:0,0|WCO:{}>", z, z));
        CHECK(r[1] == fmt::format("<Idle|MPos:{}|FS:0,0|Ov:100,100,100>", z));
        for (int i = 2; i < 10; ++i) CHECK(r[i] == fmt::format("<Idle|MPos:{}|FS:0,0>", z));
        CHECK(has_field(r[10], "WCO"));
        CHECK(has_field(r[11], "Ov"));
        CHECK(c.answer("$10=3") == "ok");  // bit 1: the buffer state
        CHECK(c.status().starts_with(fmt::format("<Idle|MPos:{}|Bf:15,128|FS:0,0", z)));
        CHECK(c.answer("$10=0") == "ok");
        CHECK(c.status().starts_with(fmt::format("<Idle|WPos:{}|FS:0,0", z)));
        CHECK(c.answer("$10=1") == "ok");
        // Accessories come with the overrides, right after a change.
        CHECK(c.answer("M3 S500") == "ok");
        CHECK(c.status() == fmt::format("<Idle|MPos:{}|FS:0,500|Ov:100,100,100|A:S>", z));
        CHECK(c.answer("M8") == "ok");
        CHECK(c.status().ends_with("|Ov:100,100,100|A:SF>"));
        CHECK(c.answer("M9") == "ok");
        CHECK(c.answer("M5") == "ok");
        CHECK(c.status().ends_with("|FS:0,0|Ov:100,100,100>"));
        // Pins only while one is active.
        CHECK_FALSE(has_field(c.status(), "Pn"));
        sim.set_safety_door(true);
        CHECK(c.wait_state("Door:1").find("|Pn:D") != std::string::npos);
        sim.set_safety_door(false);
        CHECK_FALSE(has_field(c.wait_state("Door:0"), "Pn"));
    }
    SECTION("grblHAL") {
        GrblSimulator sim(board(kHal, true));
        RawClient c = client(sim, kHal);
        c.send("\x18");
        c.until([](const std::string& l) { return l.starts_with("[MSG:"); });
        std::string z = "0.000,0.000,0.000,0.000";
        // $10=511: Bf, FS; the overrides first (after a reset with A: and TLR:), WCO next.
        CHECK(c.status() ==
              fmt::format("<Alarm|MPos:{}|Bf:100,1023|FS:0,0|Ov:100,100,100|A:|TLR:0>", z));
        CHECK(c.status() == fmt::format("<Alarm|MPos:{}|Bf:100,1023|FS:0,0|WCO:{}>", z, z));
        CHECK(c.status() == fmt::format("<Alarm|MPos:{}|Bf:100,1023|FS:0,0>", z));
        CHECK(c.answer("$H", 5000ms) == "ok");
        std::string homed = c.status();
        CHECK(homed.starts_with("<Idle|" + kHomed + "|"));
        CHECK(homed.ends_with("|H:1>"));  // once after homing
        CHECK_FALSE(has_field(c.status(), "H"));
        c.reply("$G");
        CHECK(has_field(c.status(), "H"));  // and after $G
        CHECK(c.answer("M8") == "ok");
        CHECK(c.status().ends_with("|FS:0,0|A:F>"));  // the accessories alone
        CHECK(c.answer("M9") == "ok");
        CHECK(c.status().ends_with("|FS:0,0|A:>"));  // once, empty
        CHECK_FALSE(has_field(c.status(), "A"));
        c.send("\x87");  // everything
        CHECK(last(c.until([](const std::string& l) { return l.starts_with("<"); })) ==
              fmt::format("<Idle|{}|Bf:100,1023|FS:0,0|WCO:{}|WCS:G54|Ov:100,100,100|A:|Sc:|"
                          "MPG:0|H:1|T:0|P:0|TLR:0|FW:grblHAL>",
                          kHomed, z));
    }
}

TEST_CASE("soft limits: ALARM:2 before any motion, position kept, locked until reset") {
    SECTION("GRBL 1.1h: silent to everything but reset, then answers the line") {
        GrblSimulator sim(board(kGrbl));
        RawClient c = client(sim, kGrbl);
        REQUIRE(c.answer("$H", 5000ms) == "ok");
        CHECK(c.answer("G53 G0 X1") == "ALARM:2");
        CHECK(c.next() == "[MSG:Reset to continue]");
        CHECK(sim.state() == GrblState::Alarm);
        CHECK(sim.machine_position()[0] == Approx(-719));
        c.send("?");
        c.line("$X");
        c.line("G0 X-5");
        CHECK(c.silent(300ms));
        c.send("\x18");
        CHECK(c.next() == "ok");  // the line that hit the limit returns after the reset
        CHECK(c.next() == "");
        CHECK(c.next() == "Grbl 1.1h ['$' for help]");
        CHECK(c.next() == "[MSG:'$H'|'$X' to unlock]");
        CHECK(c.status().starts_with("<Alarm|" + kHomed + "|"));
        CHECK(c.reply("$X").front() == "[MSG:Caution: Unlocked]");
        CHECK(c.answer("G91 G0 Y5") == "ok");
        CHECK(c.answer("G91 G0 Y100") == "ALARM:2");  // relative: -74 + 100 > 0
    }
    SECTION("grblHAL: answers ? and a few $ commands while locked, not the line") {
        GrblSimulator sim(board(kHal, true));
        RawClient c = client(sim, kHal);
        REQUIRE(c.answer("$H", 5000ms) == "ok");
        CHECK(c.answer("G53 G0 Z-360.5") == "ALARM:2");
        CHECK(c.next() == "[MSG:Reset to continue]");
        CHECK(c.status().starts_with("<Alarm|" + kHomed + "|"));
        CHECK(c.answer("G0 X-5") == "error:9");
        CHECK(c.answer("$X") == "error:79");
        CHECK(c.answer("$$") == "ok");
        c.send("\x18");
        CHECK(c.next() == "");
        CHECK(c.next() == "GrblHAL 1.1f ['$' or '$HELP' for help]");
        CHECK(c.next() == "[MSG:'$H'|'$X' to unlock]");
        CHECK(c.silent(200ms));
    }
    SECTION("while moving: a feed hold first, then ALARM:2 where it stopped") {
        GrblSimulator sim(board(kGrbl, false, kTimeScale));
        RawClient c = client(sim, kGrbl);
        REQUIRE(c.answer("$H", 10000ms) == "ok");
        CHECK(c.answer("G53 G0 X-100") == "ok");
        std::this_thread::sleep_for(100ms);
        c.line("G53 G0 X5");
        std::this_thread::sleep_for(20ms);  // the line first, then the report
        CHECK(c.status().starts_with("<Hold:1|"));
        auto r = c.until([](const std::string& l) { return l.starts_with("ALARM:"); });
        CHECK(last(r) == "ALARM:2");
        double x = sim.machine_position()[0];
        CHECK(x > -719);
        CHECK(x < -100);
        std::this_thread::sleep_for(100ms);
        CHECK(sim.machine_position()[0] == x);
    }
}

TEST_CASE("$20=1 needs homing (error:10), jogs beyond the travel are error:15, no alarm") {
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulatorOptions o = board(f, f == kHal);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, f);
        CHECK(c.answer("$20=1") == "error:10");
    }
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulator sim(board(f, f == kHal));
        RawClient c = client(sim, f);
        REQUIRE(c.answer("$H", 5000ms) == "ok");
        CHECK(c.answer("$J=G53 X10 F600") == "error:15");
        CHECK(c.answer("$J=G91 Y-100 F600") == "error:15");
        CHECK(c.status().starts_with("<Idle|" + kHomed));
        if (f == kHal) {
            // grblHAL's $40: a jog stops at the travel instead.
            CHECK(c.answer("$40=1") == "ok");
            CHECK(c.answer("$J=G53 X10 F6000") == "ok");
            CHECK(c.wait_state("Idle").find("MPos:0.000,-79.000") != std::string::npos);
        }
    }
}

TEST_CASE("jogging: Jog then Idle, GRBL's errors for bad jog lines, jog cancel") {
    GrblSimulatorOptions o = board(kGrbl, false, kTimeScale);
    o.homing_enabled = false;
    GrblSimulator sim(o);
    RawClient c = client(sim, kGrbl);
    CHECK(c.answer("$J=G91 X-30 F1200") == "ok");
    CHECK(c.status().starts_with("<Jog|"));
    CHECK(c.answer("G0 X0") == "error:9");  // G-code is locked out while jogging
    CHECK(c.wait_state("Idle").find("MPos:-30.000,") != std::string::npos);
    CHECK(c.answer("$J=G91 X-10") == "error:22");        // no feed rate
    CHECK(c.answer("$J=G0 X1 F100") == "error:16");      // a motion mode
    CHECK(c.answer("$J=G91 M8 X1 F100") == "error:16");  // an M-code
    CHECK(c.answer("$J=G91 X1 F100 S5") == "error:36");  // a spindle speed
    CHECK(c.answer("$JG91X1F100") == "error:3");         // no '='
    CHECK(c.answer("$J=G91 G20 X-1 F10") == "ok");       // inches, for this jog only
    CHECK(c.wait_state("Idle").find("MPos:-55.400,") != std::string::npos);
    CHECK(c.reply("$G").front() == "[GC:G0 G54 G17 G21 G90 G94 M5 M9 T0 F0 S0]");

    SECTION("0x85 ramps down and flushes every queued jog") {
        CHECK(c.answer("$J=G91 X-300 F3000") == "ok");
        CHECK(c.answer("$J=G91 X-100 F3000") == "ok");
        std::this_thread::sleep_for(150ms);
        c.send("\x85");
        std::string idle = c.wait_state("Idle", 2000ms);
        REQUIRE(idle.starts_with("<Idle|"));
        double x = report_position(idle)[0];
        CHECK(x < -55.4);
        CHECK(x > -355.4);
        CHECK(c.answer("$J=G91 X5 F3000") == "ok");  // jogging again at once
        CHECK(report_position(c.wait_state("Idle"))[0] == Approx(x + 5).margin(2e-3));
    }
    SECTION("feed hold cancels a jog too") {
        CHECK(c.answer("$J=G91 X-300 F3000") == "ok");
        std::this_thread::sleep_for(150ms);
        c.send("!");
        std::string idle = c.wait_state("Idle", 2000ms);
        CHECK(report_position(idle)[0] > -355.4);
        c.send("~");
        CHECK(c.status().starts_with("<Idle|"));
    }
}

TEST_CASE("jogs need Idle: error:8 in Alarm") {
    GrblSimulator sim(board(kGrbl));
    RawClient c = client(sim, kGrbl);
    CHECK(c.answer("$J=G91 X-1 F100") == "error:8");
    CHECK(c.answer("G0 X-1") == "error:9");
}

TEST_CASE("$N=value: kept for the board's lifetime, with each firmware's checks") {
    SECTION("GRBL 1.1h") {
        GrblSimulator sim(board(kGrbl));
        RawClient c = client(sim, kGrbl);
        CHECK(c.answer("$110=1000") == "ok");
        auto has = [&](const std::string& line) {
            auto all = c.reply("$$");
            return std::find(all.begin(), all.end(), line) != all.end();
        };
        CHECK(has("$110=1000.000"));
        c.send("\x18");
        c.until([](const std::string& l) { return l.starts_with("[MSG:"); });
        CHECK(has("$110=1000.000"));
        sim.power_cycle();
        c.until([](const std::string& l) { return l.starts_with("[MSG:"); });
        CHECK(has("$110=1000.000"));
        CHECK(sim.settings().at(110) == 1000);
        CHECK(c.answer("$999=1") == "error:3");
        CHECK(c.answer("$110=-5") == "error:4");
        CHECK(c.answer("$0=2") == "error:6");
        CHECK(c.answer("$10=abc") == "error:2");
        CHECK(c.answer("$1=1x") == "error:3");
        CHECK(c.answer("$Q") == "error:2");
        CHECK(c.answer("$10=2.7") == "ok");  // integers are truncated
        CHECK(has("$10=2"));
        CHECK(c.answer("$22=5") == "ok");  // a flag: any non-zero is 1
        CHECK(has("$22=1"));
        CHECK(c.answer("$22=0") == "ok");  // homing off takes soft limits with it
        CHECK(has("$20=0"));
        CHECK(c.answer("$20=1") == "error:10");
        CHECK(c.answer("$44=1") == "error:3");  // no homing cycle settings
    }
    SECTION("grblHAL") {
        GrblSimulator sim(board(kHal, true));
        RawClient c = client(sim, kHal);
        CHECK(c.answer("$999=1") == "error:53");
        CHECK(c.answer("$10=1.5") == "error:23");
        CHECK(c.answer("$10=1.0") == "ok");
        CHECK(c.answer("$20=2") == "error:52");
        CHECK(c.answer("$23=16") == "error:52");  // 4 axes: masks below 16
        CHECK(c.answer("$0=1") == "error:6");
        CHECK(c.answer("$110=-1") == "error:4");
        CHECK(c.answer("$Q") == "error:3");
        CHECK(c.answer("$44=8") == "ok");
        CHECK(c.reply("$44") == std::vector<std::string>{"$44=8", "ok"});
        CHECK(c.answer("$48") == "error:53");  // $44..$47 on a 4-axis board
    }
    SECTION("not while moving") {
        GrblSimulatorOptions o = board(kHal, true, kTimeScale);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, kHal);
        CHECK(c.answer("G91 G1 X-50 F600") == "ok");
        CHECK(c.answer("$110=1200") == "error:8");
    }
}

TEST_CASE("homing: GRBL silent to ?, grblHAL's cycles $44.. honoured, errors and resets") {
    SECTION("GRBL 1.1h homes every axis and answers a pending ? only at the end") {
        GrblSimulator sim(board(kGrbl, false, kTimeScale));
        RawClient c = client(sim, kGrbl);
        c.line("$H");
        std::this_thread::sleep_for(100ms);
        c.send("?");
        std::vector<std::string> during;
        CHECK(c.silent(200ms, &during));
        c.send("?");
        auto r = c.until([](const std::string& l) { return l == "ok"; }, 10000ms);
        REQUIRE(r.size() == 2);
        CHECK(r[0].starts_with("<Home|" + kHomed + "|"));
        CHECK(c.status().starts_with("<Idle|" + kHomed + "|"));
        auto all = c.reply("$$");
        CHECK(lines_of(all, "$44").empty());
    }
    SECTION("grblHAL's default cycles leave A where it was") {
        GrblSimulatorOptions o = board(kHal, true);
        o.homing_cycles.clear();  // $44=4 $45=3 $46=0 $47=0
        GrblSimulator sim(o);
        RawClient c = client(sim, kHal);
        auto all = c.reply("$$");
        CHECK(lines_of(all, "$4") == std::vector<std::string>{"$4=15", "$40=0", "$41=0", "$42=2",
                                                              "$43=1", "$44=4", "$45=3", "$46=0",
                                                              "$47=0"});
        auto r = c.reply("$H", 5000ms);
        REQUIRE(r.size() == 3);
        CHECK(r[0].starts_with("<Home|MPos:0.000,0.000,0.000,0.000|"));  // pushed at the start
        CHECK(r[1] == "[MSG:]");
        CHECK(r[2] == "ok");
        std::string st = c.status();
        CHECK(st.starts_with("<Idle|MPos:-719.000,-79.000,-359.000,0.000|"));
        CHECK(st.ends_with("|H:1>"));  // every axis of a cycle is homed
        CHECK(sim.machine_position()[3] == 0);
        // A moves only within its (unhomed, unlimited) space.
        CHECK(c.answer("G53 G0 A10") == "ok");
        CHECK(c.wait_state("Idle").find(",10.000|") != std::string::npos);
    }
    SECTION("grblHAL answers ? while homing with $10 bit 12") {
        GrblSimulatorOptions o = board(kHal, true, kTimeScale);
        o.settings[10] = 511 + 4096;
        GrblSimulator sim(o);
        RawClient c = client(sim, kHal);
        c.line("$H");
        std::this_thread::sleep_for(100ms);
        CHECK(c.status().starts_with("<Home|"));
        CHECK(last(c.until([](const std::string& l) { return l == "ok"; }, 10000ms)) == "ok");
    }
    SECTION("homing toward max ends at -pull-off") {
        GrblSimulatorOptions o = board(kGrbl);
        o.settings[23] = 0;
        GrblSimulator sim(o);
        RawClient c = client(sim, kGrbl);
        REQUIRE(c.answer("$H", 5000ms) == "ok");
        CHECK(c.status().starts_with("<Idle|MPos:-1.000,-1.000,-1.000,-1.000|"));
    }
    SECTION("homing disabled: error:5") {
        for (GrblFlavor f : {kGrbl, kHal}) {
            GrblSimulatorOptions o = board(f, f == kHal);
            o.homing_enabled = false;
            GrblSimulator sim(o);
            RawClient c = client(sim, f);
            CHECK(c.answer("$H") == "error:5");
        }
    }
    SECTION("a reset while homing: ALARM:6, GRBL answers $H, then the banner") {
        for (GrblFlavor f : {kGrbl, kHal}) {
            GrblSimulator sim(board(f, f == kHal, kTimeScale));
            RawClient c = client(sim, f);
            c.line("$H");
            std::this_thread::sleep_for(100ms);
            c.send("\x18");
            auto r = c.until(is_banner);
            REQUIRE_FALSE(r.empty());
            CHECK(lines_of(r, "<") == lines_of(r, "<Home"));  // grblHAL's pushed report
            std::erase_if(r, [](const std::string& l) { return l.starts_with("<"); });
            std::vector<std::string> want = {"ALARM:6", "ok", ""};
            if (f == kHal) want = {"ALARM:6", ""};
            want.push_back(f == kGrbl ? "Grbl 1.1h ['$' for help]"
                                      : "GrblHAL 1.1f ['$' or '$HELP' for help]");
            CHECK(r == want);
            CHECK(c.next() == "[MSG:'$H'|'$X' to unlock]");
        }
    }
    SECTION("grblHAL with $22=5: homing required, $X refused (error:46)") {
        GrblSimulatorOptions o = board(kHal, true);
        o.settings[22] = 5;
        GrblSimulator sim(o);
        RawClient c(sim.tcp_address());
        CHECK(c.status().starts_with("<Alarm|"));  // ALARM:11 came at boot, to nobody
        c.send("\x18");                            // still locked; the alarm is not announced again
        CHECK(c.until([](const std::string& l) { return l.starts_with("[MSG:"); }) ==
              std::vector<std::string>{"", "GrblHAL 1.1f ['$' or '$HELP' for help]",
                                       "[MSG:Homing cycle required]"});
        CHECK(c.answer("$X") == "error:46");
        CHECK(c.answer("$H", 5000ms) == "ok");
        c.send("\x18");
        CHECK(last(c.until(is_banner)) == "GrblHAL 1.1f ['$' or '$HELP' for help]");
        CHECK(c.silent(200ms));
        CHECK(c.status().starts_with("<Idle|"));
    }
}

TEST_CASE("M-codes: M64 and M7 are error:20 on GRBL 1.1, outputs on grblHAL") {
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulatorOptions o = board(f, f == kHal);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, f);
        std::string want = f == kGrbl ? "error:20" : "ok";
        CHECK(c.answer("M64 P0") == want);
        CHECK(c.answer("M62 P1") == want);
        CHECK(c.answer("M7") == want);
        CHECK(c.answer("M8") == "ok");
        auto ev = sim.output_events();
        CHECK(ev.size() == (f == kGrbl ? 1u : 4u));
    }
}

TEST_CASE("grblHAL's error latch survives a TCP reconnect, GRBL has none") {
    GrblSimulatorOptions o = board(kHal, true);
    o.homing_enabled = false;
    GrblSimulator sim(o);
    {
        RawClient c = client(sim, kHal);
        CHECK(c.answer("G0 Q5") == "error:20");
        CHECK(c.answer("G0 X-1") == "error:20");  // latched
    }
    RawClient d(sim.tcp_address());
    CHECK(d.answer("G0 X-1") == "error:20");  // still latched for the new client
    CHECK(d.answer("") == "ok");
    CHECK(d.answer("G0 X-1") == "ok");

    GrblSimulatorOptions g = board(kGrbl);
    g.homing_enabled = false;
    GrblSimulator grbl(g);
    RawClient e = client(grbl, kGrbl);
    CHECK(e.answer("G0 Q5") == "error:20");
    CHECK(e.answer("G0 X-1") == "ok");
}

TEST_CASE("pendant: feed hold and cycle start from the machine, the safety door") {
    GrblSimulatorOptions o = board(kHal, true, kTimeScale);
    o.homing_enabled = false;
    GrblSimulator sim(o);
    RawClient c = client(sim, kHal);
    SECTION("hold and continue a move") {
        CHECK(c.answer("G1 X-100 F1200") == "ok");
        std::this_thread::sleep_for(100ms);
        std::thread([&] { sim.press_feed_hold(); }).join();  // from another thread
        CHECK(c.status().starts_with("<Hold:"));
        std::string held = c.wait_state("Hold:0");
        REQUIRE(held.starts_with("<Hold:0|"));
        double x = report_position(held)[0];
        CHECK(x < 0);
        CHECK(x > -100);
        std::this_thread::sleep_for(100ms);
        CHECK(sim.machine_position()[0] == Approx(x).margin(1e-3));
        CHECK(sim.state() == GrblState::Hold);
        sim.press_cycle_start();
        CHECK(c.status().starts_with("<Run|"));
        CHECK(c.wait_state("Idle").find("MPos:-100.000,") != std::string::npos);
    }
    SECTION("in Idle: Hold:0 until cycle start") {
        sim.press_feed_hold();
        CHECK(c.status().starts_with("<Hold:0|"));
        sim.press_cycle_start();
        CHECK(c.status().starts_with("<Idle|"));
    }
    SECTION("the safety door stops the move, ~ resumes it once closed") {
        CHECK(c.answer("G1 X-200 F1200") == "ok");
        std::this_thread::sleep_for(100ms);
        sim.set_safety_door(true);
        CHECK(c.status().starts_with("<Door:"));
        std::string ajar = c.wait_state("Door:1");
        CHECK(has_field(ajar, "Pn"));
        c.send("~");  // ignored while the door is open
        std::this_thread::sleep_for(50ms);
        CHECK(c.status().starts_with("<Door:1|"));
        sim.set_safety_door(false);
        CHECK(c.status().starts_with("<Door:0|"));
        sim.press_cycle_start();
        CHECK(c.wait_state("Idle").find("MPos:-200.000,") != std::string::npos);
    }
}

TEST_CASE("injected faults still fire: a hard limit alarm locks grblHAL until reset") {
    GrblSimulatorOptions o = board(kHal, true);
    o.homing_enabled = false;
    o.faults = parse_fault_spec("alarm:match=X-9,code=1; error:line=2,code=33");
    GrblSimulator sim(o);
    RawClient c = client(sim, kHal);
    CHECK(c.answer("G0 X-1") == "ok");
    CHECK(c.answer("G0 X-2") == "error:33");
    CHECK(c.answer("G0 X-3") == "error:33");  // an injected error latches like a real one
    CHECK(c.answer("") == "ok");
    CHECK(c.answer("G0 X-9") == "ok");
    auto r = c.until([](const std::string& l) { return l.starts_with("[MSG:"); });
    CHECK(r == std::vector<std::string>{"ALARM:1", "[MSG:Reset to continue]"});
    CHECK(c.answer("G0 X0") == "error:9");
}

TEST_CASE("a line sent during a hold is answered once ~ resumes, grblHAL says [MSG:]") {
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulatorOptions o = board(f, f == kHal, kTimeScale);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, f);
        CHECK(c.answer("G1 X-20 F1200") == "ok");
        std::this_thread::sleep_for(50ms);
        c.send("!");
        REQUIRE(c.wait_state("Hold:0").starts_with("<Hold:0|"));
        c.line("G0 Y-1");
        CHECK(c.silent(300ms));
        c.send("~");
        auto r = c.until([](const std::string& l) { return l == "ok"; });
        CHECK(r == (f == kHal ? std::vector<std::string>{"[MSG:]", "ok"}
                              : std::vector<std::string>{"ok"}));
        CHECK(c.wait_state("Idle").find("MPos:-20.000,-1.000,") != std::string::npos);
    }
}

TEST_CASE("line ends: GRBL answers CR LF twice, grblHAL once unless the line failed") {
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulatorOptions o = board(f, f == kHal);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, f);
        c.send("G4 P0\r\n");
        std::vector<std::string> got = {c.next()};
        CHECK_FALSE(c.silent(200ms, &got) == (f == kGrbl));
        CHECK(got ==
              (f == kGrbl ? std::vector<std::string>{"ok", "ok"} : std::vector<std::string>{"ok"}));
        c.send("FOO\r\n");
        CHECK(c.next() == "error:2");
        CHECK(c.next() == "ok");  // grblHAL: the LF after a failed line is a blank line
        CHECK(c.silent(200ms));
    }
}

TEST_CASE(
    "grblHAL extras: $HX with $22 bit 1, homed state lost by a reset in motion, "
    "a $23 the switches disagree with, $RST=$") {
    SECTION("$HX") {
        GrblSimulator grbl(board(kGrbl));
        RawClient g = client(grbl, kGrbl);
        CHECK(g.answer("$HX") == "error:3");
        GrblSimulator sim(board(kHal, true));
        RawClient c = client(sim, kHal);
        CHECK(c.answer("$HX") == "error:5");
        CHECK(c.answer("$22=71") == "ok");  // + single axis commands
        CHECK(c.answer("$HX", 5000ms) == "ok");
        std::string st = c.status();
        CHECK(st.starts_with("<Idle|MPos:-719.000,0.000,0.000,0.000|"));
        CHECK(st.ends_with("|H:0,1>"));
    }
    SECTION("a reset while moving forgets the homing") {
        GrblSimulator sim(board(kHal, true, kTimeScale));
        RawClient c = client(sim, kHal);
        REQUIRE(c.answer("$H", 10000ms) == "ok");
        CHECK(c.answer("G53 G0 X-100") == "ok");
        std::this_thread::sleep_for(100ms);
        c.send("\x18");
        CHECK(c.next() == "ALARM:3");
        c.until([](const std::string& l) { return l.starts_with("[MSG:"); });
        CHECK(c.reply("$X").front() == "[MSG:Caution: Unlocked]");
        CHECK(c.reply("$#")[12].ends_with(":0]"));  // [HOME:...:0]
        CHECK(c.answer("G53 G0 X10") == "ok");      // no soft limits on unhomed axes
    }
    SECTION("$23 flipped after the switches were fitted: the seek finds nothing") {
        GrblSimulator sim(board(kGrbl));
        RawClient c = client(sim, kGrbl);
        CHECK(c.answer("$23=14") == "ok");  // X now homes toward max, its switch is at min
        CHECK(c.answer("$H", 10000ms) == "ALARM:9");
    }
    SECTION("$RST=$ restores the firmware's defaults") {
        GrblSimulator sim(board(kGrbl));
        RawClient c = client(sim, kGrbl);
        CHECK(c.reply("$RST=$") == std::vector<std::string>{"[MSG:Restoring defaults]", "ok"});
        CHECK(last(c.until(is_banner)) == "Grbl 1.1h ['$' for help]");
        CHECK(sim.settings().at(110) == 500);
        CHECK(sim.settings().at(22) == 0);
    }
}

TEST_CASE("one board on a pty and TCP at once answers both") {
    GrblSimulatorOptions o = board(kHal, true);
    o.pty = true;
    o.homing_enabled = false;
    GrblSimulator sim(o);
    RawClient tcp(sim.tcp_address());
    RawClient pty(sim.pty_path());
    CHECK(tcp.answer("G53 G0 X-5") == "ok");
    CHECK(pty.wait_state("Idle").find("MPos:-5.000,") != std::string::npos);
    drain(tcp);  // what the board sent, it sent to both
    CHECK(tcp.status().starts_with("<Idle|MPos:-5.000,"));
}

TEST_CASE("a burst of ? gets one report, as the firmware's status flag does") {
    for (GrblFlavor f : {kGrbl, kHal}) {
        GrblSimulatorOptions o = board(f, f == kHal);
        o.homing_enabled = false;
        GrblSimulator sim(o);
        RawClient c = client(sim, f);
        c.send(std::string(200, '?'));
        CHECK(c.next().starts_with("<Idle|"));
        CHECK(drain(c).size() < 10);  // at most a few more (one per read), never one per '?'
        CHECK(c.answer("G4 P0") == "ok");
    }
}
