#include "core/drawing.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"
#include "core/image.h"

using namespace btf;

namespace {
Rgb pixel(const std::vector<uint8_t>& px, int w, int x, int y) {
    size_t i = (size_t(y) * w + x) * 3;
    return {px[i], px[i + 1], px[i + 2]};
}
bool same(Rgb a, Rgb b) {
    return a.r == b.r && a.g == b.g && a.b == b.b;
}
}  // namespace

TEST_CASE("drawing: the raster and the SVG show the same primitives") {
    Drawing d(100, 60, {255, 255, 255});
    d.line(10, 10, 90, 10, {255, 0, 0}, 3);
    d.disc(50, 40, 8, {0, 0, 255});
    d.circle(20, 40, 10, {0, 128, 0}, 2);
    d.text(60, 30, 7, "A1", {0, 0, 0});
    auto px = d.rasterize();
    REQUIRE(px.size() == 100 * 60 * 3);
    CHECK(same(pixel(px, 100, 50, 10), {255, 0, 0}));      // on the line
    CHECK(same(pixel(px, 100, 50, 20), {255, 255, 255}));  // off it
    CHECK(same(pixel(px, 100, 50, 40), {0, 0, 255}));      // disc centre
    CHECK(same(pixel(px, 100, 29, 40), {0, 128, 0}));      // on the circle
    CHECK(same(pixel(px, 100, 20, 40), {255, 255, 255}));  // its hollow centre
    CHECK(same(pixel(px, 100, 62, 30), {0, 0, 0}));        // top of the 'A' (row 0 = .XXX.)
    CHECK(same(pixel(px, 100, 60, 30), {255, 255, 255}));

    std::string svg = d.to_svg();
    CHECK_THAT(svg, Catch::StartsWith(
                        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"100\" height=\"60\""));
    CHECK_THAT(svg,
               Catch::Contains("<line x1=\"10\" y1=\"10\" x2=\"90\" y2=\"10\" stroke=\"#ff0000\""));
    CHECK_THAT(svg, Catch::Contains("<circle cx=\"50\" cy=\"40\" r=\"8\" fill=\"#0000ff\""));
    CHECK_THAT(svg, Catch::Contains(">A1</text>"));
}

TEST_CASE("drawing: written as SVG or PNG by extension, anything else names the file") {
    Drawing d(20, 10, {255, 255, 255});
    d.text(1, 1, 7, "it's", {0, 0, 0});
    const auto dir = std::filesystem::temp_directory_path();
    write_drawing(dir / "btf_drawing_test.PNG", d);
    CHECK(read_image(dir / "btf_drawing_test.PNG").width() == 20);
    write_drawing(dir / "btf_drawing_test.svg", d);
    CHECK(drawing_extension_supported("a.Svg"));
    CHECK_FALSE(drawing_extension_supported("a.jpg"));
    CHECK_THROWS_WITH(write_drawing(dir / "btf_drawing_test.jpg", d),
                      Catch::Contains("btf_drawing_test.jpg: ") &&
                          Catch::Contains("must be a .svg or .png file"));
    CHECK_FALSE(std::filesystem::exists(dir / "btf_drawing_test.jpg"));
    std::filesystem::remove(dir / "btf_drawing_test.PNG");
    std::filesystem::remove(dir / "btf_drawing_test.svg");
}
