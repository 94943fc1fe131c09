#include "rig/grbl_codes.h"

#include <catch2/catch.hpp>

#include <set>

using namespace btf;

namespace {

template <class Code>
void check_table(std::span<const GrblCodeInfo<Code>> table,
                 std::optional<GrblCodeInfo<Code>> (*info)(int), std::string (*text)(int)) {
    std::set<int> codes;
    int previous = 0;
    for (const auto& row : table) {
        int code = wire_code(row.code);
        INFO("code " << code);
        CHECK(codes.insert(code).second);  // no duplicate codes
        CHECK(code > previous);            // in code order
        previous = code;
        CHECK_FALSE(row.title.empty());
        CHECK_FALSE(row.meaning.empty());
        auto back = info(code);
        REQUIRE(back);
        CHECK(back->code == row.code);
        CHECK(text(code) == std::string(row.title) + ": " + std::string(row.meaning));
    }
}

}  // namespace

TEST_CASE("grbl codes: every table row round-trips through its wire code, none twice") {
    check_table(grbl_error_table(), grbl_error_info, grbl_error_text);
    check_table(grbl_alarm_table(), grbl_alarm_info, grbl_alarm_text);
    CHECK(grbl_error_table().size() == 36);  // GRBL 1.1: 1..17 and 20..38
    CHECK(grbl_alarm_table().size() == 9);
}

TEST_CASE("grbl codes: enum values are the wire codes, and unknown codes still get a text") {
    CHECK(wire_code(GrblError::GcodeUndefinedFeedRate) == 22);
    CHECK(wire_code(GrblAlarm::HomingFailApproach) == 9);
    CHECK(grbl_error_text(GrblError::GcodeUnsupportedCommand).starts_with("Unsupported command"));
    CHECK(grbl_alarm_text(GrblAlarm::HardLimit).starts_with("Hard limit triggered"));
    CHECK_FALSE(grbl_error_info(18));
    CHECK_FALSE(grbl_alarm_info(0));
    CHECK(grbl_error_text(18) ==
          "error 18 is not a GRBL 1.1 code (a grblHAL/FluidNC extension; see its documentation)");
    CHECK(grbl_alarm_text(14).starts_with("alarm 14 is not a GRBL 1.1 code"));
    CHECK(grbl_alarm_loses_position(wire_code(GrblAlarm::AbortCycle)));
    CHECK_FALSE(grbl_alarm_loses_position(wire_code(GrblAlarm::ProbeFailContact)));
    CHECK(grbl_alarm_loses_position(14));
}
