#include "dataset/dataset_inspect.h"

#include <fmt/format.h>

#include <algorithm>
#include <set>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "dataset/checksum.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

/// "0:1 30:6 45:8" rings of a direction list (theta in degrees : count), for the summary.
std::string rings(const std::vector<SampleDirection>& dirs) {
    std::vector<std::pair<std::string, int>> out;
    for (const auto& d : dirs) {
        std::string t = format_degrees(d.direction.theta_deg());
        if (out.empty() || out.back().first != t)
            out.push_back({t, 1});
        else
            ++out.back().second;
    }
    std::string s;
    for (const auto& [t, n] : out) s += fmt::format("{}{}:{}", s.empty() ? "" : " ", t, n);
    return s;
}

/// Why a captured sample was not taken at its pair ("the light was at theta=10.00 phi=90.00,
/// 35.00 deg from the pair's ..."), or "" when both directions are within `max_deg`: a rig
/// that reached somewhere else (a wrong schedule step) records wrong but plausible data.
std::string off_pair(const DatasetEntry& e, double max_deg) {
    std::string out;
    auto check = [&](const char* what, const Direction& achieved, const Direction& requested) {
        double off = achieved.angle_to(requested).degrees().value;
        if (!(off > max_deg)) return;
        out += fmt::format("{}the {} was at {}, {:.2f} deg from the pair's {}",
                           out.empty() ? "" : "; ", what, achieved.to_string(), off,
                           requested.to_string());
    };
    check("camera", e.view_achieved, e.view_requested);
    check("light", e.light_achieved, e.light_requested);
    return out;
}

}  // namespace

std::string describe_dataset(const Dataset& d) {
    size_t total = d.entries.size();
    std::string s;
    s += fmt::format("dataset   {}\n", d.dir.string());
    s += fmt::format("sampling  {}: {} views x {} lights = {} pairs\n", d.sampling.name,
                     d.sampling.views.size(), d.sampling.lights.size(), total);
    s += fmt::format("  views   theta:count {}\n", rings(d.sampling.views));
    s += fmt::format("  lights  theta:count {}\n", rings(d.sampling.lights));
    s += fmt::format("images    {}x{}, {} channels\n", d.width, d.height, d.channels);
    s += fmt::format("rig       {}\n", d.rig_name);
    s += fmt::format("camera    {}\n", d.camera);
    s += fmt::format("seed      {}\n", d.seed);
    s += fmt::format("captured  {} ({:.1f} %)\n", d.count(SampleStatus::Captured),
                     total ? 100.0 * double(d.count(SampleStatus::Captured)) / double(total) : 0.0);
    s += fmt::format("missing   {}\n", d.count(SampleStatus::Missing));
    s += fmt::format("excluded  {}\n", d.count(SampleStatus::Excluded));
    return s;
}

VerifyReport verify_dataset(const Dataset& d, const VerifyOptions& options) {
    VerifyReport report;
    report.captured = d.count(SampleStatus::Captured);
    report.missing = d.count(SampleStatus::Missing);
    report.excluded = d.count(SampleStatus::Excluded);
    ProgressBar bar("verify", report.captured, options.quiet);
    std::set<std::string> listed;
    for (const auto& e : d.entries) {
        if (!e.file.empty()) listed.insert(fs::path(e.file).lexically_normal().string());
        if (e.status != SampleStatus::Captured) continue;
        fs::path path = d.dir / e.file;
        std::string where = fmt::format("{} (view {} light {})", path.string(), e.view, e.light);
        auto bad = [&](const std::string& what) {
            report.problems.push_back(where + ": " + what);
            report.bad_pairs.push_back({e.view, e.light});
        };
        ++report.checked;
        bar.advance();
        DirectionDeviation& dev = report.deviation;
        const double ov = e.view_achieved.angle_to(e.view_requested).degrees().value,
                     ol = e.light_achieved.angle_to(e.light_requested).degrees().value;
        ++dev.samples;
        dev.mean_view_deg += ov;
        dev.mean_light_deg += ol;
        dev.max_view_deg = std::max(dev.max_view_deg, ov);
        dev.max_light_deg = std::max(dev.max_light_deg, ol);
        if (std::max(ov, ol) > options.grid_warning_deg) ++dev.over_warning;
        if (std::string off = off_pair(e, options.max_direction_error_deg); !off.empty()) {
            bad(off);
            continue;
        }
        std::error_code ec;
        if (!fs::is_regular_file(path, ec)) {
            bad("file is missing");
            continue;
        }
        if (!options.checksums) continue;
        try {
            std::string sum = file_checksum(path);
            if (sum != e.checksum) {
                bad(fmt::format("checksum {} differs from the manifest's {}", sum, e.checksum));
                continue;
            }
            if (options.decode_images) load_sample_image(d, e);
        } catch (const Error& err) {
            bad(err.what());
        }
    }
    bar.finish();
    DirectionDeviation& dev = report.deviation;
    if (dev.samples) {
        dev.mean_view_deg /= double(dev.samples);
        dev.mean_light_deg /= double(dev.samples);
    }
    if (dev.over_warning)
        report.warnings.push_back(fmt::format(
            "{} of {} captured samples were taken more than {:.2f} deg from their pair's "
            "nominal directions (camera up to {:.2f} deg, light up to {:.2f} deg): the fit "
            "places every sample on the sampling grid, so their directions are wrong by that "
            "much in the model; correct the rig's offsets (or the camera model's mounting "
            "errors) and capture again",
            dev.over_warning, dev.samples, options.grid_warning_deg, dev.max_view_deg,
            dev.max_light_deg));
    std::error_code ec;
    for (const fs::path& sub : {fs::path(), fs::path("images")})
        for (const fs::path& p : stale_temporaries(d.dir / sub))
            report.stale_temporaries.push_back((sub / p.filename()).string());
    for (const auto& f : fs::directory_iterator(d.dir / "images", ec)) {
        if (!f.is_regular_file()) continue;
        std::string rel = (fs::path("images") / f.path().filename()).string();
        if (!listed.count(rel)) report.stray_files.push_back(rel);
    }
    std::sort(report.stray_files.begin(), report.stray_files.end());
    return report;
}

}  // namespace btf
