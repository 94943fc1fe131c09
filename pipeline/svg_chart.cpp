// SVG line charts for the pipeline report.
#include "pipeline/svg_chart.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace btf {

std::string xml_escape(const std::string& text) {
    std::string out;
    out.reserve(text.size());
    for (char c : text) {
        switch (c) {
            case '&': out += "&amp;"; break;
            case '<': out += "&lt;"; break;
            case '>': out += "&gt;"; break;
            case '"': out += "&quot;"; break;
            case '\'': out += "&#39;"; break;
            default: out += c;
        }
    }
    return out;
}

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

}  // namespace

std::string chart_svg(const Chart& chart) {
    double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
    for (const auto& s : chart.series)
        for (auto [x, y] : s.points) {
            if (!std::isfinite(x) || !std::isfinite(y)) continue;
            if (chart.log_x && !(x > 0))
                throw Error(fmt::format("chart '{}': x = {} on a log axis", chart.title, x));
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
        }
    if (!(x1 >= x0)) throw Error(fmt::format("chart '{}' has no points", chart.title));
    auto tx = [&](double x) { return chart.log_x ? std::log10(x) : x; };
    double lx0 = tx(x0), lx1 = tx(x1);
    if (chart.x_range) lx0 = tx(chart.x_range->first), lx1 = tx(chart.x_range->second);
    if (chart.y_range) {
        y0 = chart.y_range->first, y1 = chart.y_range->second;
    } else {
        const double pad = y1 > y0 ? 0.06 * (y1 - y0) : std::max(1.0, std::abs(y0) * 0.1);
        y0 -= pad, y1 += pad;
    }
    if (!(lx1 > lx0)) lx0 -= 0.5, lx1 += 0.5;
    if (!chart.x_range && !chart.log_x) {
        const double pad = 0.03 * (lx1 - lx0);
        lx0 -= pad, lx1 += pad;
    }

    const double left = 64, right = 16, top = 30, bottom = 46;
    const double pw = chart.width - left - right, ph = chart.height - top - bottom;
    auto px = [&](double x) { return left + (tx(x) - lx0) / (lx1 - lx0) * pw; };
    auto py = [&](double y) { return top + (1 - (y - y0) / (y1 - y0)) * ph; };

    std::string s = fmt::format(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" "
        "viewBox=\"0 0 {0} {1}\" font-family=\"sans-serif\" font-size=\"12\">\n"
        "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
        "<text x=\"{2}\" y=\"18\" text-anchor=\"middle\" font-size=\"14\" "
        "font-weight=\"bold\">{3}</text>\n",
        chart.width, chart.height, left + pw / 2, xml_escape(chart.title));
    // Grid and tick labels.
    for (double t : nice_ticks(y0, y1, 6)) {
        s += fmt::format(
            "<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>"
            "<text x=\"{3:.1f}\" y=\"{4:.1f}\" text-anchor=\"end\">{5}</text>\n",
            left, left + pw, py(t), left - 6, py(t) + 4, tick_label(t));
    }
    std::vector<double> xt;
    if (chart.log_x) {
        for (double d = std::floor(lx0); d <= std::ceil(lx1); d += 1)
            for (double m : {1.0, 2.0, 5.0}) {
                const double v = m * std::pow(10.0, d);
                if (std::log10(v) >= lx0 - 1e-9 && std::log10(v) <= lx1 + 1e-9) xt.push_back(v);
            }
    } else {
        xt = nice_ticks(lx0, lx1, 8);
    }
    for (double t : xt)
        s += fmt::format(
            "<line x1=\"{0:.1f}\" x2=\"{0:.1f}\" y1=\"{1:.1f}\" y2=\"{2:.1f}\" stroke=\"#ddd\"/>"
            "<text x=\"{0:.1f}\" y=\"{3:.1f}\" text-anchor=\"middle\">{4}</text>\n",
            px(t), top, top + ph, top + ph + 16, tick_label(t));
    s += fmt::format(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n"
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n"
        "<text transform=\"translate(16 {}) rotate(-90)\" text-anchor=\"middle\">{}</text>\n",
        left, top, pw, ph, left + pw / 2, chart.height - 8, xml_escape(chart.x_label),
        top + ph / 2, xml_escape(chart.y_label));
    // Lines, clipped to the plot area.
    s += fmt::format(
        "<clipPath id=\"plot\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\n"
        "<g clip-path=\"url(#plot)\">\n",
        left, top, pw, ph);
    for (const auto& series : chart.series) {
        std::string pts;
        for (auto [x, y] : series.points)
            if (std::isfinite(x) && std::isfinite(y)) pts += fmt::format("{:.1f},{:.1f} ", px(x), py(y));
        s += fmt::format(
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"1.8\"{} points=\"{}\"/>\n",
            series.color, series.dashed ? " stroke-dasharray=\"6 4\"" : "", pts);
        if (series.markers)
            for (auto [x, y] : series.points)
                if (std::isfinite(x) && std::isfinite(y))
                    s += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"3\" fill=\"{}\"/>\n",
                                     px(x), py(y), series.color);
    }
    s += "</g>\n";
    // Legend, top right inside the plot.
    double ly = top + 14;
    for (const auto& series : chart.series) {
        s += fmt::format(
            "<line x1=\"{0:.1f}\" x2=\"{1:.1f}\" y1=\"{2:.1f}\" y2=\"{2:.1f}\" stroke=\"{3}\" "
            "stroke-width=\"2\"{5}/><text x=\"{4:.1f}\" y=\"{6:.1f}\">{7}</text>\n",
            left + pw - 170, left + pw - 148, ly, series.color, left + pw - 142,
            series.dashed ? " stroke-dasharray=\"6 4\"" : "", ly + 4, xml_escape(series.label));
        ly += 16;
    }
    s += "</svg>\n";
    return s;
}

}  // namespace btf
