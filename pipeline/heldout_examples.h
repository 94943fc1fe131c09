// The report's held-out examples: which held-out pairs to show (spread over different lights,
// so the figure shows how the model follows the lighting, not one light several times) and
// the legend bar of their error images (|synthesis − truth| as core/image_ops' colour map,
// labelled in the images' radiance units).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/direction.h"

namespace btf {

/// Up to n indices of candidate pairs (their lights and views), the first candidate first,
/// each next one the candidate whose light is farthest (in angle) from the lights already
/// chosen, and among equally far lights the one whose view is farthest from the views
/// chosen; so the lights differ whenever the candidates hold n different ones. Ties go to
/// the lower index. Pure; btf::Error when the lists differ in length.
std::vector<size_t> spread_over_lights(const std::vector<Direction>& lights,
                                       const std::vector<Direction>& views, size_t n);

/// A scale for the error images: `fraction` of `peak` rounded down to 1, 2 or 5 × 10^k, so
/// the legend's labels read cleanly. Positive (1 when peak is not).
double error_scale(double peak, double fraction = 0.25);

/// The legend bar of error_heatmap(…, scale) as a self-contained SVG: the colour ramp from
/// black (0) through red and yellow to white (scale and above), ticks labelled in radiance
/// units, and a caption saying what is shown.
std::string error_legend_svg(double scale);

}  // namespace btf
