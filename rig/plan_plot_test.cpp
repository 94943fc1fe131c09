// The plan plot: the drawing of a small schedule, written as PNG and SVG.
#include "rig/plan_plot.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"
#include "core/image.h"

using namespace btf;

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
    CHECK_THROWS_WITH(write_plan_plot(dir / "btf_plot_test.jpg", plan, std::nullopt),
                      Catch::StartsWith((dir / "btf_plot_test.jpg").string() + ": ") &&
                          Catch::Contains("must be a .svg or .png file"));
    CHECK_FALSE(std::filesystem::exists(dir / "btf_plot_test.jpg"));
    std::filesystem::remove(dir / "btf_plot_test.png");
    std::filesystem::remove(dir / "btf_plot_test.svg");
}
