// The option-value parser: what it accepts, and one error shape naming option and value.
#include "cli/option_values.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>

using namespace btf;
using namespace btf::cli;

TEST_CASE("Directions parse as THETA,PHI in degrees") {
    const Direction d = parse_direction("--view", "30,45");
    CHECK(d.theta_deg().value == Approx(30));
    CHECK(d.phi_deg().value == Approx(45));
    CHECK(parse_direction("--view", "0,0").theta_deg().value == Approx(0).margin(1e-12));
    CHECK(parse_direction("--light", "90,-120").phi_deg().value == Approx(240));
    CHECK(parse_direction("--light", "+12.5,1e2").theta_deg().value == Approx(12.5));
}

TEST_CASE("Bad directions name the option and the value in one shape") {
    const auto message = [](const char* text) {
        try {
            parse_direction("--view", text);
        } catch (const InputError& e) {
            CHECK(e.exit_code() == 2);
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    CHECK(message("30,abc") == "--view: \"30,abc\" is not THETA,PHI in degrees");
    for (const char* bad :
         {"30", "30,", ",30", "30,45,0", "", "nan,0", "30,inf", "1e400,0", "30 ,45", "30;45"})
        CHECK(message(bad) == fmt::format("--view: \"{}\" is not THETA,PHI in degrees", bad));
    CHECK(message("95,0") == "--view: \"95,0\": theta 95 is outside [0, 90] degrees");
    CHECK(message("-5,0") == "--view: \"-5,0\": theta -5 is outside [0, 90] degrees");
    CHECK(message("30,1e308") == "--view: \"30,1e308\": phi 1e+308 is outside [-360, 360] degrees");
}

TEST_CASE("Ranks parse as V,L or V,L,P") {
    const TuckerRanks r = parse_ranks("--ranks", "12,8");
    CHECK((r.view == 12 && r.light == 8 && r.pixel == 0));
    const TuckerRanks p = parse_ranks("--ranks", "12,8,40");
    CHECK((p.view == 12 && p.light == 8 && p.pixel == 40));
    for (const char* bad : {"8", "8,x", "8,0", "8,-1", "8,2.5", "1,2,3,4", "8,,2", "8,99999999999"})
        CHECK_THROWS_WITH(
            parse_ranks("--ranks", bad),
            fmt::format("--ranks: \"{}\" is not V,L or V,L,P (positive whole ranks)", bad));
}

TEST_CASE("NAME=ADDRESS pairs split at the first '='") {
    const auto [name, address] = parse_name_address("--controller", "main=tcp:127.0.0.1:2000");
    CHECK(name == "main");
    CHECK(address == "tcp:127.0.0.1:2000");
    CHECK(parse_name_address("--controller", "a=b=c").second == "b=c");
    for (const char* bad : {"main", "=x", "main=", ""})
        CHECK_THROWS_WITH(parse_name_address("--controller", bad),
                          fmt::format("--controller: \"{}\" is not NAME=ADDRESS", bad));
}

TEST_CASE("Ranges reject non-finite and outside values, naming the option") {
    CHECK(check_range("--energy", 0.5, {0, true}, {1}) == 0.5);
    CHECK(check_range("--energy", 1, {0, true}, {1}) == 1);
    CHECK_THROWS_WITH(check_range("--energy", 0, {0, true}, {1}), "--energy: 0 is outside (0, 1]");
    CHECK_THROWS_WITH(check_range("--energy", 1.5, {0, true}, {1}),
                      "--energy: 1.5 is outside (0, 1]");
    CHECK_THROWS_WITH(check_range("--energy", std::nan(""), {0, true}, {1}),
                      Catch::StartsWith("--energy: nan is outside"));
}

TEST_CASE("for_option puts the option in front of a library's error") {
    CHECK_THROWS_WITH(
        for_option("--ranks", []() -> int { throw InputError("ranks (4, 1)", "too big"); }),
        "--ranks: ranks (4, 1): too big");
    CHECK(for_option("--ranks", [] { return 3; }) == 3);
}

TEST_CASE("Image sizes are WIDTHxHEIGHT in whole pixels within 1 .. 16384") {
    CHECK(parse_image_size("--size", "640x480") == std::pair{640, 480});
    CHECK(parse_image_size("--size", "1x16384") == std::pair{1, 16384});
    for (const char* bad : {"640", "640x", "x480", "64by48", "640x480x2", "6.5x4", "nanx4"})
        CHECK_THROWS_WITH(parse_image_size("--size", bad),
                          fmt::format("--size: \"{}\" is not WIDTHxHEIGHT in pixels", bad));
    CHECK_THROWS_WITH(parse_image_size("--size", "0x480"), "--size: 0 is outside [1, 16384]");
    CHECK_THROWS_WITH(parse_image_size("--size", "640x20000"),
                      "--size: 20000 is outside [1, 16384]");
}
