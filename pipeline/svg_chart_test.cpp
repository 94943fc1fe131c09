// The report's SVG line charts.
#include "pipeline/svg_chart.h"

#include <catch2/catch.hpp>

#include "core/error.h"

using namespace btf;

TEST_CASE("svg chart: ticks, escaped text, log axis") {
    const auto t = nice_ticks(0, 10, 5);
    REQUIRE(t.size() == 6);
    CHECK(t[1] == Approx(2));
    Chart c;
    c.title = "T<1>";
    c.log_x = true;
    c.series.push_back({"it's", "#000", {{10, 1}, {1000, 2}}});
    const std::string svg = chart_svg(c);
    CHECK(svg.find("<svg") == 0);
    CHECK(svg.find("T&lt;1&gt;") != std::string::npos);
    CHECK(svg.find("<polyline") != std::string::npos);
    CHECK(svg.find(">it&#39;s</text>") != std::string::npos);
    CHECK(svg.find(">1000</text>") != std::string::npos);  // a tick of the log axis
    CHECK(svg.rfind("</svg>\n") == svg.size() - 7);
    c.series[0].points.push_back({0, 3});
    CHECK_THROWS_AS(chart_svg(c), Error);
    Chart empty;
    CHECK_THROWS_AS(chart_svg(empty), Error);
}
