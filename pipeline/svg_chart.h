// Small self-contained line charts for the pipeline report (error against ranks and
// storage, axis positions against time), written with SvgDocument (core/svg.h). No scripts,
// no external files.
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace btf {

/// One line of a chart: (x, y) points in data units, drawn in order.
struct ChartSeries {
    std::string label;
    std::string color = "#1f77b4";
    std::vector<std::pair<double, double>> points;
    bool markers = true;  ///< a dot at every point
    bool dashed = false;
};

struct Chart {
    std::string title, x_label, y_label;
    std::vector<ChartSeries> series;
    int width = 640, height = 360;
    bool log_x = false;  ///< logarithmic x axis (all x > 0)
    /// Fixed axis ranges (default: the data's, padded); lets two charts share a scale.
    std::optional<std::pair<double, double>> x_range, y_range;
};

/// The chart as an SVG document. Throws btf::Error for a chart without points, or a log
/// axis with a non-positive x.
std::string chart_svg(const Chart& chart);

/// "Nice" tick positions covering [lo, hi] (1, 2, 5 × 10^k steps), about `count` of them.
std::vector<double> nice_ticks(double lo, double hi, int count = 6);

}  // namespace btf
