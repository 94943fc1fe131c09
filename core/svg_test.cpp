#include "core/svg.h"

#include <catch2/catch.hpp>

using namespace btf;

TEST_CASE("svg: escaping covers &, <, >, \" and '") {
    CHECK(xml_escape("a<b&\"c\"") == "a&lt;b&amp;&quot;c&quot;");
    CHECK(xml_escape("it's > 1") == "it&#39;s &gt; 1");
    CHECK(xml_escape("plain") == "plain");
}

TEST_CASE("svg: numbers with at most two decimals") {
    CHECK(svg_number(640) == "640");
    CHECK(svg_number(12.5) == "12.5");
    CHECK(svg_number(-3.256) == "-3.26");
    CHECK(svg_number(-0.001) == "0");
    CHECK(svg_number(100) == "100");
}

TEST_CASE("svg: a document of elements, text and containers") {
    SvgDocument svg(100, 60, {{"font-size", 12}});
    svg.element("rect", {{"width", "100%"}, {"fill", "#fff"}});
    svg.open("g", {{"clip-path", "url(#plot)"}});
    svg.element("line", {{"x1", 10.0}, {"y1", 2.5}, {"stroke", "#ff0000"}});
    svg.close();
    svg.text_element("text", {{"x", 5}, {"title", "a\"b"}}, "T<1>");
    svg.open("g", {});
    const std::string s = svg.str();
    CHECK(s ==
          "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"100\" height=\"60\" "
          "viewBox=\"0 0 100 60\" font-size=\"12\">\n"
          "<rect width=\"100%\" fill=\"#fff\"/>\n"
          "<g clip-path=\"url(#plot)\">\n"
          "<line x1=\"10\" y1=\"2.5\" stroke=\"#ff0000\"/>\n"
          "</g>\n"
          "<text x=\"5\" title=\"a&quot;b\">T&lt;1&gt;</text>\n"
          "<g>\n</g>\n</svg>\n");
}
