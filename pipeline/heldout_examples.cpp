#include "pipeline/heldout_examples.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/svg.h"
#include "pipeline/svg_chart.h"

namespace btf {

std::vector<size_t> spread_over_lights(const std::vector<Direction>& lights,
                                       const std::vector<Direction>& views, size_t n) {
    std::vector<size_t> chosen;
    if (lights.empty() || n == 0) return chosen;
    if (views.size() != lights.size())
        throw Error("held-out examples: as many views as lights needed");
    // Smallest angle (as 1 − cos) from each candidate's light, and view, to the chosen ones.
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> light_distance(lights.size(), inf), view_distance(lights.size(), inf);
    std::vector<char> taken(lights.size(), 0);
    size_t next = 0;
    while (chosen.size() < std::min(n, lights.size())) {
        chosen.push_back(next);
        taken[next] = 1;
        for (size_t i = 0; i < lights.size(); ++i) {
            light_distance[i] = std::min(light_distance[i], 1.0 - lights[i].dot(lights[next]));
            view_distance[i] = std::min(view_distance[i], 1.0 - views[i].dot(views[next]));
        }
        size_t best = lights.size();
        for (size_t i = 0; i < lights.size(); ++i) {
            if (taken[i]) continue;
            if (best == lights.size() || light_distance[i] > light_distance[best] + 1e-12 ||
                (light_distance[i] >= light_distance[best] - 1e-12 &&
                 view_distance[i] > view_distance[best] + 1e-12))
                best = i;
        }
        if (best == lights.size()) break;
        next = best;
    }
    return chosen;
}

double error_scale(double peak, double fraction) {
    const double s = (peak > 0 && std::isfinite(peak) ? peak : 4.0) * fraction;
    if (!(s > 0)) return 1.0;
    const double p = std::pow(10.0, std::floor(std::log10(s)));
    for (double m : {5.0, 2.0, 1.0})
        if (m * p <= s * (1 + 1e-12)) return m * p;
    return p;
}

std::string error_legend_svg(double scale) {
    const double width = 420, height = 64, x0 = 20, x1 = 400, y0 = 22, bar = 14;
    SvgDocument svg(width, height, {{"font-family", "sans-serif"}, {"font-size", 11}});
    // The ramp of error_heatmap: red, green, blue rise in turn over thirds of the scale.
    svg.open("defs", {})
        .open("linearGradient", {{"id", "error-ramp"}, {"x1", "0"}, {"x2", "1"}})
        .element("stop", {{"offset", "0"}, {"stop-color", "#000000"}})
        .element("stop", {{"offset", "0.3333"}, {"stop-color", "#ff0000"}})
        .element("stop", {{"offset", "0.6667"}, {"stop-color", "#ffff00"}})
        .element("stop", {{"offset", "1"}, {"stop-color", "#ffffff"}})
        .close()
        .close();
    svg.text_element("text", {{"x", x0}, {"y", 14.0}},
                     "|synthesis − truth|, mean over channels (radiance, as the images)");
    svg.element("rect", {{"x", x0},
                         {"y", y0},
                         {"width", x1 - x0},
                         {"height", bar},
                         {"fill", "url(#error-ramp)"},
                         {"stroke", "#444"}});
    auto tick = [&](double t, const std::string& label) {
        const double x = x0 + (x1 - x0) * t / scale;
        svg.element(
            "line",
            {{"x1", x}, {"x2", x}, {"y1", y0 + bar}, {"y2", y0 + bar + 4}, {"stroke", "#444"}});
        svg.text_element("text", {{"x", x}, {"y", y0 + bar + 16}, {"text-anchor", "middle"}},
                         label);
    };
    for (double t : nice_ticks(0, scale, 5))
        if (t >= 0 && t < scale * 0.9) tick(t, fmt::format("{:g}", t));
    tick(scale, fmt::format("≥ {:g}", scale));
    return svg.str();
}

}  // namespace btf
