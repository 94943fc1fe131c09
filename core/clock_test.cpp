#include "core/clock.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>

using namespace btf;

TEST_CASE("format_hms rounds to whole seconds and carries into minutes and hours") {
    CHECK(format_hms(0) == "0:00:00");
    CHECK(format_hms(59.6) == "0:01:00");
    CHECK(format_hms(3723) == "1:02:03");
    CHECK(format_hms(36000) == "10:00:00");
    CHECK(format_hms(-5) == "0:00:00");
}

TEST_CASE("seconds_since counts up from its start") {
    auto start = std::chrono::steady_clock::now();
    CHECK(seconds_since(start) >= 0);
    CHECK(seconds_since(start - std::chrono::seconds(2)) >= 2.0);
    CHECK(seconds_since(start - std::chrono::seconds(2)) < 60.0);
}

TEST_CASE("format_hms never overflows: huge or infinite or NaN durations") {
    CHECK(format_hms(3600e6) == "1000000:00:00");
    CHECK(format_hms(1e300) == "over 1000000:00:00");
    CHECK(format_hms(std::numeric_limits<double>::infinity()) == "over 1000000:00:00");
    CHECK(format_hms(std::nan("")) == "over 1000000:00:00");
}
