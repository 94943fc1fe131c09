#include "acquisition/bonn_import.h"

#include <fmt/format.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <vector>

#include "core/error.h"
#include "core/progress.h"
#include "core/srgb.h"
#include "dataset/checksum.h"

namespace btf {

namespace fs = std::filesystem;

std::optional<BonnAngles> parse_bonn_name(const fs::path& file) {
    std::string stem = file.stem().string();
    const char* keys[4] = {"tl", "pl", "tv", "pv"};
    std::optional<double> values[4];
    size_t start = 0;
    while (start <= stem.size()) {
        size_t end = stem.find('_', start);
        if (end == std::string::npos) end = stem.size();
        std::string token = stem.substr(start, end - start);
        start = end + 1;
        for (int k = 0; k < 4; ++k) {
            if (token.size() < 3 || token.compare(0, 2, keys[k]) != 0) continue;
            double v;
            const char* b = token.data() + 2;
            const char* e = token.data() + token.size();
            auto [ptr, ec] = std::from_chars(b, e, v);
            if (ec != std::errc() || ptr != e || !(*b >= '0' && *b <= '9')) continue;
            if (values[k])
                throw InputError(file.string(),
                                 fmt::format("'{}' appears twice in the name", keys[k]));
            values[k] = v;
        }
    }
    int found = 0;
    for (const auto& v : values) found += v.has_value();
    if (found == 0) return std::nullopt;
    if (found < 4) {
        std::string absent;
        for (int k = 0; k < 4; ++k)
            if (!values[k]) absent += fmt::format("{}{}", absent.empty() ? "" : ", ", keys[k]);
        throw InputError(
            file.string(),
            fmt::format("Bonn-style name lacks {} (expected ..._tlTTT_plPPP_tvTTT_pvPPP)", absent));
    }
    for (int k : {0, 2})
        if (*values[k] > 90)
            throw InputError(file.string(), fmt::format("{}{} is below the horizon (theta > 90)",
                                                        keys[k], *values[k]));
    for (int k : {1, 3})
        if (*values[k] >= 360)
            throw InputError(file.string(),
                             fmt::format("{}{} is not an azimuth below 360", keys[k], *values[k]));
    return BonnAngles{*values[0], *values[1], *values[2], *values[3]};
}

namespace {

struct Found {
    fs::path path;
    BonnAngles angles;
    int view = -1, light = -1;
};

/// Distinct (theta, phi) pairs sorted by theta then phi, as a direction list with ids.
std::vector<SampleDirection> directions(std::map<std::pair<double, double>, int>& ids) {
    std::vector<SampleDirection> out;
    for (auto& [tp, id] : ids) {
        id = int(out.size());
        out.push_back({id, Direction::from_spherical(Degrees(tp.first), Degrees(tp.second))});
    }
    return out;
}

/// Writes the manifest, then every image (in parallel), then the manifest again.
void write_images(const std::vector<Found>& found, Dataset& d, const fs::path& dest,
                  const BonnImportOptions& options) {
    write_dataset_manifest(d);  // creates dest/images
    ProgressBar bar("import", found.size(), options.quiet);
    tbb::parallel_for(size_t(0), found.size(), [&](size_t i) {
        const Found& f = found[i];
        Image img = read_image(f.path);
        if (img.width() != d.width || img.height() != d.height || img.channels() != d.channels)
            throw InputError(
                f.path.string(),
                fmt::format("image is {}x{}x{}, the first ({}) is {}x{}x{}", img.width(),
                            img.height(), img.channels(), found.front().path.filename().string(),
                            d.width, d.height, d.channels));
        if (options.srgb) srgb_decode(img);
        // Each task owns its entry; entries are not resized, so no lock is needed.
        DatasetEntry& e = *d.find(f.view, f.light);
        e.file = sample_file_name(f.view, f.light);
        e.reason.clear();
        write_image(dest / e.file, img, sample_attributes(d, e), {options.format, "zip"});
        e.checksum = file_checksum(dest / e.file);
        e.status = SampleStatus::Captured;
        bar.advance();
    });
    bar.finish();
    write_dataset_manifest(d);
}

}  // namespace

Dataset import_bonn_folder(const fs::path& source, const fs::path& dest,
                           const BonnImportOptions& options) {
    std::error_code ec;
    if (!fs::is_directory(source, ec)) throw InputError(source.string(), "no such folder");
    if (fs::exists(dest, ec) && !(fs::is_directory(dest, ec) && fs::is_empty(dest, ec)))
        throw InputError(dest.string(), "already exists and is not an empty folder");

    std::vector<Found> found;
    for (const auto& f : fs::directory_iterator(source)) {
        if (!f.is_regular_file()) continue;
        if (auto a = parse_bonn_name(f.path())) found.push_back({f.path(), *a});
    }
    if (found.empty())
        throw InputError(source.string(),
                         "no images named in the Bonn style (..._tl015_pl000_tv030_pv120.png)");
    std::sort(found.begin(), found.end(),
              [](const Found& a, const Found& b) { return a.path < b.path; });

    std::map<std::pair<double, double>, int> view_ids, light_ids;
    for (const auto& f : found) {
        view_ids[{f.angles.view_theta, f.angles.view_phi}] = 0;
        light_ids[{f.angles.light_theta, f.angles.light_phi}] = 0;
    }
    Sampling sampling;
    sampling.name = options.sampling_name.empty()
                        ? "imported:" + fs::absolute(source).lexically_normal().filename().string()
                        : options.sampling_name;
    if (view_ids.size() > size_t(kMaxSamplingDirections) ||
        light_ids.size() > size_t(kMaxSamplingDirections))
        throw InputError(source.string(),
                         fmt::format("{} view and {} light directions; at most {} each",
                                     view_ids.size(), light_ids.size(), kMaxSamplingDirections));
    sampling.views = directions(view_ids);
    sampling.lights = directions(light_ids);
    std::map<std::pair<int, int>, const Found*> by_pair;
    for (auto& f : found) {
        f.view = view_ids.at({f.angles.view_theta, f.angles.view_phi});
        f.light = light_ids.at({f.angles.light_theta, f.angles.light_phi});
        auto [it, fresh] = by_pair.insert({{f.view, f.light}, &f});
        if (!fresh)
            throw InputError(f.path.string(), fmt::format("same view and light angles as {}",
                                                          it->second->path.filename().string()));
    }

    // Every image's header is read (and checked against the first) before anything is
    // written, so that an unreadable or odd one stops the import with nothing left behind.
    const ImageInfo first = read_image_info(found.front().path);
    if (first.channels > 4)
        throw InputError(found.front().path.string(),
                         fmt::format("{} channels; a dataset holds 1 to 4", first.channels));
    for (const auto& f : found) {
        const ImageInfo info = read_image_info(f.path);
        if (info.width != first.width || info.height != first.height ||
            info.channels != first.channels)
            throw InputError(f.path.string(),
                             fmt::format("image is {}x{}x{}, the first ({}) is "
                                         "{}x{}x{}",
                                         info.width, info.height, info.channels,
                                         found.front().path.filename().string(), first.width,
                                         first.height, first.channels));
    }
    Dataset d = make_dataset(dest, sampling, options.rig_name,
                             "imported from " + fs::absolute(source).lexically_normal().string(), 0,
                             first.width, first.height, first.channels);
    for (auto& e : d.entries) e.reason = "not in the imported folder";
    // Pixels can still fail to decode (a truncated file): then what this import wrote goes.
    const bool created = !fs::exists(dest, ec);
    try {
        write_images(found, d, dest, options);
    } catch (...) {
        if (created)
            fs::remove_all(dest, ec);
        else
            for (const auto& f : std::vector<fs::directory_entry>(fs::directory_iterator(dest, ec),
                                                                  fs::directory_iterator()))
                fs::remove_all(f.path(), ec);
        throw;
    }
    return d;
}

}  // namespace btf
