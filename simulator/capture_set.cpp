#include "simulator/capture_set.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <chrono>

#include "core/clock.h"
#include "core/error.h"
#include "core/progress.h"

namespace btf {

ImageAttributes capture_attributes(const CaptureHeader& header, const std::string& surface_spec,
                                   int spp) {
    ImageAttributes a;
    add_capture_header(a, header);
    a["btf:surface"] = surface_spec;
    a["btf:spp"] = spp;
    return a;
}

void write_capture(const Renderer& renderer, const Direction& view, const Direction& light,
                   uint64_t seed, const std::filesystem::path& path,
                   const std::filesystem::path& preview, const CaptureFileOptions& options) {
    Image image = renderer.render(view, light, seed);
    CaptureHeader header;
    header.view = view;
    header.light = light;
    header.seed = seed;
    write_image(path, image,
                capture_attributes(header, renderer.surface().spec, renderer.options().spp),
                {options.format, "zip"});
    if (!preview.empty()) write_preview_png(preview, image, options.preview_exposure);
}

std::string capture_file_name(int view_id, int light_id) {
    return fmt::format("v{:03d}_l{:03d}.exr", view_id, light_id);
}

CaptureSetResult write_capture_set(const Renderer& renderer, const std::vector<CapturePair>& jobs,
                                   int light_count, uint64_t seed, const std::filesystem::path& dir,
                                   const CaptureFileOptions& options, bool quiet) {
    for (const CapturePair& job : jobs) {
        if (!job.view.in_upper_hemisphere() || !job.light.in_upper_hemisphere())
            throw InputError(fmt::format("pair (view {}, light {})", job.view_id, job.light_id),
                             "direction below the horizon");
    }
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw InputError(dir.string(), "cannot create folder: " + ec.message());

    auto start = std::chrono::steady_clock::now();
    ProgressBar progress("render", jobs.size(), quiet);
    std::vector<RenderStats> stats(jobs.size());
    tbb::parallel_for(size_t(0), jobs.size(), [&](size_t k) {
        const CapturePair& job = jobs[k];
        uint64_t s = sample_seed(
            seed, uint64_t(job.view_id) * uint64_t(light_count) + uint64_t(job.light_id));
        Image image = renderer.render(job.view, job.light, s, &stats[k]);
        CaptureHeader header{job.view_id, job.light_id, job.view, job.light, seed};
        ImageAttributes attrs =
            capture_attributes(header, renderer.surface().spec, renderer.options().spp);
        attrs["btf:sample_seed"] = fmt::format("{}", s);
        write_image(dir / capture_file_name(job.view_id, job.light_id), image, attrs,
                    {options.format, "zip"});
        progress.advance();
    });
    progress.finish();
    CaptureSetResult result;
    result.images = jobs.size();
    result.seconds = seconds_since(start);
    for (const RenderStats& s : stats) {
        result.stats.primary += s.primary;
        result.stats.shadow += s.shadow;
        result.stats.bounce += s.bounce;
        result.stats.missed += s.missed;
    }
    return result;
}

}  // namespace btf
