// YAML text helpers: numbers rounded to what they mean.
#include "core/yaml_text.h"

#include <catch2/catch.hpp>

using namespace btf;

TEST_CASE("yaml_fixed rounds and drops trailing zeros") {
    CHECK(yaml_fixed(1.23456, 3) == "1.235");
    CHECK(yaml_fixed(2.5, 3) == "2.5");
    CHECK(yaml_fixed(3600, 3) == "3600");
    CHECK(yaml_fixed(-0.0001, 3) == "0");
    CHECK(yaml_fixed(-1.25, 1) == "-1.2");  // round half to even of the binary value
    CHECK(yaml_seconds(0.30000000000000004) == "0.3");
    CHECK(yaml_angle(14.999999999999998) == "15");
    CHECK(yaml_angle(22.5) == "22.5");
    CHECK(yaml_angle(-0.00000001) == "0");
    CHECK(yaml_angle(1.0 / 3) == "0.333333");
}
