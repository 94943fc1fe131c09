// SVG line charts for the pipeline report.
#include "pipeline/svg_chart.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/svg.h"

namespace btf {

std::vector<double> nice_ticks(double lo, double hi, int count) {
    if (!(hi > lo)) return {lo};
    const double raw = (hi - lo) / std::max(1, count);
    const double mag = std::pow(10.0, std::floor(std::log10(raw)));
    double step = mag;
    for (double m : {1.0, 2.0, 5.0, 10.0})
        if (m * mag >= raw) {
            step = m * mag;
            break;
        }
    std::vector<double> ticks;
    for (double t = std::ceil(lo / step - 1e-9) * step; t <= hi + step * 1e-9; t += step)
        ticks.push_back(std::abs(t) < step * 1e-9 ? 0.0 : t);
    return ticks;
}

namespace {

std::string tick_label(double v) {
    const double a = std::abs(v);
    if (a >= 1e6 || (a > 0 && a < 1e-3)) return fmt::format("{:.3g}", v);
    if (a >= 100 || v == std::round(v)) return fmt::format("{:.0f}", v);
    return fmt::format("{:.3g}", v);
}

/// Where data points go on the page: the plot area inside the margins and the data ranges
/// (x in log10 units on a log axis).
struct Frame {
    double left = 64, right = 16, top = 30, bottom = 46;
    double pw = 0, ph = 0, lx0 = 0, lx1 = 0, y0 = 0, y1 = 0;
    bool log_x = false;
    double tx(double x) const { return log_x ? std::log10(x) : x; }
    double px(double x) const { return left + (tx(x) - lx0) / (lx1 - lx0) * pw; }
    double py(double y) const { return top + (1 - (y - y0) / (y1 - y0)) * ph; }
};

Frame chart_frame(const Chart& chart) {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const auto& s : chart.series)
        for (auto [x, y] : s.points) {
            if (!std::isfinite(x) || !std::isfinite(y)) continue;
            if (chart.log_x && !(x > 0))
                throw Error(fmt::format("chart '{}': x = {} on a log axis", chart.title, x));
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    if (!(x1 >= x0)) throw Error(fmt::format("chart '{}' has no points", chart.title));
    Frame f;
    f.log_x = chart.log_x;
    f.lx0 = f.tx(x0), f.lx1 = f.tx(x1);
    if (chart.x_range) f.lx0 = f.tx(chart.x_range->first), f.lx1 = f.tx(chart.x_range->second);
    if (chart.y_range) {
        y0 = chart.y_range->first, y1 = chart.y_range->second;
    } else {
        const double pad = y1 > y0 ? 0.06 * (y1 - y0) : std::max(1.0, std::abs(y0) * 0.1);
        y0 -= pad, y1 += pad;
    }
    f.y0 = y0, f.y1 = y1;
    if (!(f.lx1 > f.lx0)) f.lx0 -= 0.5, f.lx1 += 0.5;
    if (!chart.x_range && !chart.log_x) {
        const double pad = 0.03 * (f.lx1 - f.lx0);
        f.lx0 -= pad, f.lx1 += pad;
    }
    f.pw = chart.width - f.left - f.right;
    f.ph = chart.height - f.top - f.bottom;
    return f;
}

/// x tick positions: 1, 2, 5 × 10^k on a log axis, nice_ticks otherwise.
std::vector<double> x_ticks(const Frame& f) {
    if (!f.log_x) return nice_ticks(f.lx0, f.lx1, 8);
    std::vector<double> xt;
    for (double d = std::floor(f.lx0); d <= std::ceil(f.lx1); d += 1)
        for (double m : {1.0, 2.0, 5.0}) {
            const double v = m * std::pow(10.0, d);
            if (std::log10(v) >= f.lx0 - 1e-9 && std::log10(v) <= f.lx1 + 1e-9) xt.push_back(v);
        }
    return xt;
}

/// Grid lines with tick labels, the plot's frame and the axis labels.
void draw_axes(SvgDocument& svg, const Chart& chart, const Frame& f) {
    for (double t : nice_ticks(f.y0, f.y1, 6)) {
        svg.element("line", {{"x1", f.left},
                             {"x2", f.left + f.pw},
                             {"y1", f.py(t)},
                             {"y2", f.py(t)},
                             {"stroke", "#ddd"}});
        svg.text_element("text", {{"x", f.left - 6}, {"y", f.py(t) + 4}, {"text-anchor", "end"}},
                         tick_label(t));
    }
    for (double t : x_ticks(f)) {
        svg.element("line", {{"x1", f.px(t)},
                             {"x2", f.px(t)},
                             {"y1", f.top},
                             {"y2", f.top + f.ph},
                             {"stroke", "#ddd"}});
        svg.text_element("text",
                         {{"x", f.px(t)}, {"y", f.top + f.ph + 16}, {"text-anchor", "middle"}},
                         tick_label(t));
    }
    svg.element("rect", {{"x", f.left},
                         {"y", f.top},
                         {"width", f.pw},
                         {"height", f.ph},
                         {"fill", "none"},
                         {"stroke", "#444"}});
    svg.text_element("text",
                     {{"x", f.left + f.pw / 2}, {"y", chart.height - 8}, {"text-anchor", "middle"}},
                     chart.x_label);
    svg.text_element(
        "text",
        {{"transform", fmt::format("translate(16 {}) rotate(-90)", svg_number(f.top + f.ph / 2))},
         {"text-anchor", "middle"}},
        chart.y_label);
}

/// The series' lines and markers, clipped to the plot area.
void draw_series(SvgDocument& svg, const Chart& chart, const Frame& f) {
    svg.open("clipPath", {{"id", "plot"}});
    svg.element("rect", {{"x", f.left}, {"y", f.top}, {"width", f.pw}, {"height", f.ph}});
    svg.close();
    svg.open("g", {{"clip-path", "url(#plot)"}});
    for (const auto& series : chart.series) {
        std::string pts;
        for (auto [x, y] : series.points)
            if (std::isfinite(x) && std::isfinite(y))
                pts += fmt::format("{},{} ", svg_number(f.px(x)), svg_number(f.py(y)));
        SvgAttributes line{{"fill", "none"}, {"stroke", series.color}, {"stroke-width", 1.8}};
        if (series.dashed) line.emplace_back("stroke-dasharray", "6 4");
        line.emplace_back("points", pts);
        svg.element("polyline", line);
        if (series.markers)
            for (auto [x, y] : series.points)
                if (std::isfinite(x) && std::isfinite(y))
                    svg.element(
                        "circle",
                        {{"cx", f.px(x)}, {"cy", f.py(y)}, {"r", 3}, {"fill", series.color}});
    }
    svg.close();
}

/// The legend, top right inside the plot.
void draw_legend(SvgDocument& svg, const Chart& chart, const Frame& f) {
    double ly = f.top + 14;
    const double x = f.left + f.pw - 170;
    for (const auto& series : chart.series) {
        SvgAttributes line{{"x1", x},  {"x2", x + 22},           {"y1", ly},
                           {"y2", ly}, {"stroke", series.color}, {"stroke-width", 2}};
        if (series.dashed) line.emplace_back("stroke-dasharray", "6 4");
        svg.element("line", line);
        svg.text_element("text", {{"x", x + 28}, {"y", ly + 4}}, series.label);
        ly += 16;
    }
}

}  // namespace

std::string chart_svg(const Chart& chart) {
    const Frame f = chart_frame(chart);
    SvgDocument svg(chart.width, chart.height, {{"font-family", "sans-serif"}, {"font-size", 12}});
    svg.element("rect", {{"width", "100%"}, {"height", "100%"}, {"fill", "white"}});
    svg.text_element("text",
                     {{"x", f.left + f.pw / 2},
                      {"y", 18},
                      {"text-anchor", "middle"},
                      {"font-size", 14},
                      {"font-weight", "bold"}},
                     chart.title);
    draw_axes(svg, chart, f);
    draw_series(svg, chart, f);
    draw_legend(svg, chart, f);
    return svg.str();
}

}  // namespace btf
