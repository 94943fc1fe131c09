#include "rig/plan_plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/clock.h"

namespace btf {

namespace {

constexpr Rgb kInk{30, 30, 30}, kLabel{120, 120, 120}, kGrid{200, 200, 200}, kSample{20, 20, 20},
    kWhite{255, 255, 255};

// Blue -> cyan -> green -> yellow -> red as t goes 0 -> 1.
Rgb progress_colour(double t) {
    static constexpr Rgb stops[] = {
        {40, 60, 200}, {0, 170, 200}, {40, 170, 60}, {230, 180, 0}, {210, 40, 30}};
    t = std::clamp(t, 0.0, 1.0) * 4;
    int i = std::min(3, int(t));
    double f = t - i;
    auto mix = [&](uint8_t a, uint8_t b) { return uint8_t(std::lround(a + (b - a) * f)); };
    return {mix(stops[i].r, stops[i + 1].r), mix(stops[i].g, stops[i + 1].g),
            mix(stops[i].b, stops[i + 1].b)};
}

struct Panel {
    double cx, cy, radius;
    // Equidistant polar projection: radius proportional to theta, phi counter-clockwise from +x.
    std::pair<double, double> at(const Direction& d) const {
        double r = radius * d.theta_deg().value / 90.0, phi = d.phi().value;
        return {cx + r * std::cos(phi), cy - r * std::sin(phi)};
    }
};

void draw_panel(Drawing& dr, const Panel& p, const std::string& title) {
    dr.text(p.cx, p.cy - p.radius - 34, 14, title, kInk, TextAnchor::Middle);
    for (int theta : {30, 60, 90}) {
        dr.circle(p.cx, p.cy, p.radius * theta / 90.0, kGrid, theta == 90 ? 2 : 1);
        dr.text(p.cx + p.radius * theta / 90.0 * std::cos(0.6) + 3,
                p.cy - p.radius * theta / 90.0 * std::sin(0.6) - 12, 9, fmt::format("{}", theta),
                kLabel);
    }
    dr.line(p.cx - p.radius, p.cy, p.cx + p.radius, p.cy, kGrid, 1);
    dr.line(p.cx, p.cy - p.radius, p.cx, p.cy + p.radius, kGrid, 1);
    dr.text(p.cx + p.radius + 6, p.cy - 4, 9, "PHI=0", kInk);
    dr.text(p.cx, p.cy - p.radius - 16, 9, "PHI=90", kInk, TextAnchor::Middle);
}

// The path through a sequence of directions (one per step); moves to the same direction
// draw nothing.
void draw_path(Drawing& dr, const Panel& p, const std::vector<Direction>& path) {
    size_t n = path.size();
    for (size_t k = 1; k < n; ++k) {
        if (path[k].angle_to(path[k - 1]).value < 1e-9) continue;
        auto [x0, y0] = p.at(path[k - 1]);
        auto [x1, y1] = p.at(path[k]);
        dr.line(x0, y0, x1, y1, progress_colour(double(k) / double(std::max<size_t>(n - 1, 1))), 2,
                0.75);
    }
    if (n > 0) {
        auto [x, y] = p.at(path.front());
        dr.circle(x, y, 9, progress_colour(0), 2.5);
        dr.text(x + 11, y + 4, 9, "START", progress_colour(0));
    }
}

void draw_samples(Drawing& dr, const Panel& p, const std::vector<SampleDirection>& samples) {
    for (const auto& s : samples) {
        auto [x, y] = p.at(s.direction);
        dr.disc(x, y, 4.5, kWhite);
        dr.disc(x, y, 3.5, kSample);
    }
}

}  // namespace

Drawing plan_drawing(const Schedule& s, std::optional<double> naive_total_s) {
    Drawing dr(1240, 760, kWhite);
    std::string title = fmt::format("BTF PLAN: {} ON {} ({} ORDER)", s.sampling.name, s.rig.name,
                                    s.order.empty() ? "optimized" : s.order);
    dr.text(620, 16, 21, title, kInk, TextAnchor::Middle);
    std::string totals = fmt::format("{} PAIRS: {} SCHEDULED, {} EXCLUDED.  TOTAL {} (MOVES {})",
                                     s.sampling.pair_count(), s.steps.size(), s.excluded.size(),
                                     format_hms(s.total_s), format_hms(s.moves_s));
    if (naive_total_s) totals += fmt::format(".  NAIVE ORDER {}", format_hms(*naive_total_s));
    dr.text(620, 50, 14, totals, kInk, TextAnchor::Middle);

    Panel camera{320, 400, 270}, light{920, 400, 270};
    draw_panel(dr, camera,
               fmt::format("CAMERA PATH, {} VIEWS (SAMPLE FRAME)", s.sampling.views.size()));
    draw_panel(dr, light,
               fmt::format("LIGHT PATH, {} LIGHTS (SAMPLE FRAME)", s.sampling.lights.size()));

    std::vector<Direction> views, lights;
    for (const auto& st : s.steps) {
        views.push_back(s.sampling.views[st.view].direction);
        lights.push_back(s.sampling.lights[st.light].direction);
    }
    draw_path(dr, camera, views);
    draw_path(dr, light, lights);
    draw_samples(dr, camera, s.sampling.views);
    draw_samples(dr, light, s.sampling.lights);

    // Colour key for the step number.
    double x0 = 420, x1 = 820, y = 722;
    for (int k = 0; k < 100; ++k)
        dr.line(x0 + (x1 - x0) * k / 100.0, y, x0 + (x1 - x0) * (k + 1) / 100.0, y,
                progress_colour(k / 99.0), 10);
    dr.text(x0 - 10, y - 5, 11, "STEP 1", kInk, TextAnchor::End);
    dr.text(x1 + 10, y - 5, 11, fmt::format("STEP {}", s.steps.size()), kInk);
    return dr;
}

void write_plan_plot(const std::filesystem::path& path, const Schedule& schedule,
                     std::optional<double> naive_total_s) {
    write_drawing(path, plan_drawing(schedule, naive_total_s));
}

}  // namespace btf
