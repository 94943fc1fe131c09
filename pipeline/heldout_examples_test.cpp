#include "pipeline/heldout_examples.h"

#include <catch2/catch.hpp>
#include <set>

#include "core/error.h"
#include "core/image.h"
#include "core/image_ops.h"

using namespace btf;

TEST_CASE("Held-out examples are spread over different lights") {
    // Candidates as a held-out set lists them: all views of one light, then the next light.
    std::vector<Direction> lights, views;
    for (int l = 0; l < 5; ++l)
        for (int v = 0; v < 6; ++v) {
            lights.push_back(Direction::from_spherical(Degrees(20.0 + 10 * l), Degrees(70.0 * l)));
            views.push_back(Direction::from_spherical(Degrees(10.0 * v), Degrees(50.0 * v)));
        }
    const auto shown = spread_over_lights(lights, views, 4);
    REQUIRE(shown.size() == 4);
    CHECK(shown[0] == 0);
    std::set<std::pair<double, double>> distinct;
    std::set<double> view_thetas;
    for (size_t i : shown) {
        distinct.insert({lights[i].theta().value, lights[i].phi().value});
        view_thetas.insert(views[i].theta().value);
    }
    CHECK(distinct.size() == 4);
    CHECK(view_thetas.size() > 1);  // the views vary too
    // More asked than there are candidates: each once; one light only: the first candidates.
    CHECK(spread_over_lights(lights, views, 100).size() == lights.size());
    const std::vector<Direction> same(3, Direction());
    CHECK(spread_over_lights(same, same, 2) == std::vector<size_t>{0, 1});
    CHECK(spread_over_lights({}, {}, 3).empty());
    CHECK_THROWS_AS(spread_over_lights(lights, same, 2), Error);
}

TEST_CASE("The error legend is labelled in radiance units on the error images' scale") {
    CHECK(error_scale(4.0) == Approx(1.0));
    CHECK(error_scale(0.9) == Approx(0.2));
    CHECK(error_scale(30.0) == Approx(5.0));
    CHECK(error_scale(0.0) == Approx(1.0));
    const std::string svg = error_legend_svg(0.2);
    CHECK(svg.find("<svg") != std::string::npos);
    CHECK(svg.find("linearGradient") != std::string::npos);
    CHECK(svg.find(">0<") != std::string::npos);
    CHECK(svg.find("≥ 0.2<") != std::string::npos);
    CHECK(svg.find("radiance") != std::string::npos);
    // The ramp's ends are those of the error images at that scale: 0 black, the scale white.
    Image a(2, 1, 1), b(2, 1, 1);
    a.at(1, 0, 0) = 0.2f;
    const auto px = error_heatmap(a, b, 0.2);
    CHECK(px[0] == 0);
    CHECK(px[3] == 255);
    CHECK(px[5] == 255);
    CHECK(svg.find("#000000") != std::string::npos);
    CHECK(svg.find("#ffffff") != std::string::npos);
}
