// The picture of a capture schedule people check before a long run: the view and light
// samples on the hemisphere (polar projection, one panel each) and the path the camera and
// the light take in the sample frame, coloured from the first step to the last.
#pragma once

#include <filesystem>
#include <optional>

#include "core/drawing.h"
#include "rig/schedule.h"

namespace btf {

/// The plot; `naive_total_s`, when given, is quoted in the title for comparison.
Drawing plan_drawing(const Schedule& schedule, std::optional<double> naive_total_s = {});

/// Writes plan_drawing to a .svg or .png file (write_drawing).
void write_plan_plot(const std::filesystem::path& path, const Schedule& schedule,
                     std::optional<double> naive_total_s);

}  // namespace btf
