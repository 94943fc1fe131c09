#include "rig/drawing.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"
#include "core/image.h"
#include "rig/plan_plot.h"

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
               Catch::Contains(
                   "<line x1=\"10.00\" y1=\"10.00\" x2=\"90.00\" y2=\"10.00\" stroke=\"#ff0000\""));
    CHECK_THAT(svg,
               Catch::Contains("<circle cx=\"50.00\" cy=\"40.00\" r=\"8.00\" fill=\"#0000ff\""));
    CHECK_THAT(svg, Catch::Contains(">A1</text>"));
}

TEST_CASE("the plan plot writes PNG and SVG and rejects other extensions") {
    Sampling s = parse_sampling_yaml(
        "name: tiny\nviews: [{theta_deg: 30, count: 3}]\nlights: [{theta_deg: 60, count: 2}]\n",
        "t.yaml");
    Schedule plan = plan_schedule(load_rig("arm4"), s);
    auto dir = std::filesystem::temp_directory_path();
    write_plan_plot(dir / "btf_plot_test.png", plan, 12.0);
    Image img = read_image(dir / "btf_plot_test.png");
    CHECK(img.width() == 1240);
    CHECK(img.height() == 760);
    // Not blank: some dark pixels (samples, text) on the white page.
    int dark = 0;
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) dark += img.at(x, y, 0) < 0.2f;
    CHECK(dark > 1000);
    write_plan_plot(dir / "btf_plot_test.svg", plan, std::nullopt);
    CHECK(std::filesystem::file_size(dir / "btf_plot_test.svg") > 1000);
    CHECK_THROWS_WITH(
        write_plan_plot(dir / "btf_plot_test.jpg", plan, std::nullopt),
        Catch::StartsWith("--plot: ") && Catch::Contains("must be a .svg or .png file"));
    CHECK_FALSE(std::filesystem::exists(dir / "btf_plot_test.jpg"));
    std::filesystem::remove(dir / "btf_plot_test.png");
    std::filesystem::remove(dir / "btf_plot_test.svg");
}
