#include "dataset/dataset.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <map>
#include <optional>
#include <utility>

#include "core/atomic_file.h"
#include "core/capture_header.h"
#include "core/direction_list_yaml.h"
#include "core/error.h"
#include "core/yaml_fields.h"
#include "core/yaml_text.h"
#include "dataset/checksum.h"
#include "dataset/manifest_rebuild.h"

namespace btf {

namespace fs = std::filesystem;

std::string_view sample_status_name(SampleStatus status) {
    switch (status) {
        case SampleStatus::Captured:
            return "captured";
        case SampleStatus::Missing:
            return "missing";
        case SampleStatus::Excluded:
            return "excluded";
    }
    return "missing";
}

const DatasetEntry* Dataset::find(int view, int light) const {
    return const_cast<Dataset*>(this)->find(view, light);
}

DatasetEntry* Dataset::find(int view, int light) {
    int nl = int(sampling.lights.size());
    if (view < 0 || light < 0 || view >= int(sampling.views.size()) || light >= nl) return nullptr;
    size_t i = size_t(view) * size_t(nl) + size_t(light);
    // Entries are kept view-major; fall back to a search if someone reordered them.
    if (i < entries.size() && entries[i].view == view && entries[i].light == light)
        return &entries[i];
    for (auto& e : entries)
        if (e.view == view && e.light == light) return &e;
    return nullptr;
}

size_t Dataset::count(SampleStatus status) const {
    size_t n = 0;
    for (const auto& e : entries) n += e.status == status;
    return n;
}

Dataset make_dataset(fs::path dir, Sampling sampling, std::string rig_name, std::string camera,
                     uint64_t seed, int width, int height, int channels) {
    Dataset d;
    d.dir = std::move(dir);
    d.sampling = std::move(sampling);
    d.rig_name = std::move(rig_name);
    d.camera = std::move(camera);
    d.seed = seed;
    d.width = width;
    d.height = height;
    d.channels = channels;
    d.entries.reserve(d.sampling.views.size() * d.sampling.lights.size());
    for (const auto& v : d.sampling.views) {
        for (const auto& l : d.sampling.lights) {
            DatasetEntry e;
            e.view = v.id;
            e.light = l.id;
            e.view_requested = e.view_achieved = v.direction;
            e.light_requested = e.light_achieved = l.direction;
            d.entries.push_back(std::move(e));
        }
    }
    return d;
}

std::string sample_file_name(int view, int light) {
    return fmt::format("images/v{:03d}_l{:03d}.exr", view, light);
}

ImageAttributes sample_attributes(const Dataset& d, const DatasetEntry& e) {
    ImageAttributes a;
    add_capture_header(a, {e.view, e.light, e.view_achieved, e.light_achieved, d.seed});
    add_direction_attributes(a, "view_requested", e.view_requested);
    add_direction_attributes(a, "light_requested", e.light_requested);
    a["btf:camera"] = d.camera;
    // OpenImageIO stamps the write time unless given one; empty means none, so a sample's
    // file depends only on its pixels and angles (resumed runs bit-identical).
    a["DateTime"] = std::string();
    return a;
}

// ---- writing ----------------------------------------------------------------------------

std::string format_degrees(Degrees angle) {
    // 12 significant digits (1e-10 degree near 90) hide the last-bit noise of acos/atan2, so
    // text -> Direction -> text gives back the same text and resumed runs write the same bytes.
    double v = angle.value;
    if (v == 0) v = 0;  // no "-0"
    std::string s = fmt::format("{:.12g}", v);
    // An azimuth a hair below 360 prints as 360, which reads back as 0 (or 360 - 1e-14).
    return s == "-0" || s == "360" ? "0" : s;
}

namespace {

/// {theta: .., phi: ..} in degrees.
std::string angles(const Direction& d) {
    return fmt::format("{{theta: {}, phi: {}}}", format_degrees(d.theta_deg()),
                       format_degrees(d.phi_deg()));
}

void format_directions(std::string& out, const char* key,
                       const std::vector<SampleDirection>& dirs) {
    out += fmt::format("  {}:\n", key);
    if (dirs.empty()) out.pop_back(), out += " []\n";
    for (const auto& s : dirs)
        out += fmt::format("    - {{id: {}, theta: {}, phi: {}}}\n", s.id,
                           format_degrees(s.direction.theta_deg()),
                           format_degrees(s.direction.phi_deg()));
}

}  // namespace

std::string format_dataset_manifest(const Dataset& d) {
    std::string out;
    out += fmt::format("format: {}\n", kDatasetFormat);
    out += fmt::format("rig: {}\n", yaml_quoted(d.rig_name));
    out += fmt::format("camera: {}\n", yaml_quoted(d.camera));
    out += fmt::format("seed: {}\n", d.seed);
    out += fmt::format("image: {{width: {}, height: {}, channels: {}}}\n", d.width, d.height,
                       d.channels);
    out += fmt::format("summary: {{captured: {}, missing: {}, excluded: {}}}\n",
                       d.count(SampleStatus::Captured), d.count(SampleStatus::Missing),
                       d.count(SampleStatus::Excluded));
    out += "sampling:\n";
    out += fmt::format("  name: {}\n", yaml_quoted(d.sampling.name));
    format_directions(out, "views", d.sampling.views);
    format_directions(out, "lights", d.sampling.lights);
    out += "entries:";
    out += d.entries.empty() ? " []\n" : "\n";
    for (const auto& e : d.entries) {
        out += fmt::format(
            "  - {{view: {}, light: {}, status: {}, view_requested: {}, light_requested: {}, "
            "view_achieved: {}, light_achieved: {}",
            e.view, e.light, sample_status_name(e.status), angles(e.view_requested),
            angles(e.light_requested), angles(e.view_achieved), angles(e.light_achieved));
        if (!e.file.empty()) out += fmt::format(", file: {}", yaml_quoted(e.file));
        if (!e.checksum.empty()) out += fmt::format(", checksum: {}", yaml_quoted(e.checksum));
        if (!e.reason.empty()) out += fmt::format(", reason: {}", yaml_quoted(e.reason));
        out += "}\n";
    }
    return out;
}

void write_dataset_manifest(const Dataset& d) {
    std::error_code ec;
    fs::create_directories(d.dir / "images", ec);
    if (ec)
        throw Error(
            fmt::format("{}: cannot create the dataset folder: {}", d.dir.string(), ec.message()));
    // Manifest temporaries of killed runs (a handful of names here, unlike images/).
    remove_stale_temporaries(d.dir);
    write_file_atomically(d.dir / "dataset.yaml", format_dataset_manifest(d));
}

// ---- reading ----------------------------------------------------------------------------

namespace {

Direction read_angles(YamlMap& parent, const std::string& key) {
    YamlMap m = parent.map(key);
    double theta = m.required<double>("theta");
    double phi = m.number("phi", -360, 360);
    m.finish();
    if (theta < 0 || theta > 180)
        m.fail("theta", fmt::format("{} is outside 0..180 degrees", theta));
    return Direction::from_spherical(Degrees(theta), Degrees(phi));
}

uint64_t read_seed(YamlMap& m, const std::string& key) {
    std::string s = m.required<std::string>(key);
    std::optional<uint64_t> seed = parse_seed(s);
    if (!seed) m.fail(key, fmt::format("expected an unsigned 64-bit integer, got '{}'", s));
    return *seed;
}

SampleStatus parse_status(YamlMap& m, const std::string& key) {
    std::string s = m.required<std::string>(key);
    if (s == "captured") return SampleStatus::Captured;
    if (s == "missing") return SampleStatus::Missing;
    if (s == "excluded") return SampleStatus::Excluded;
    m.fail(key, fmt::format("'{}' is not one of captured, missing, excluded", s));
}

/// A relative path inside the dataset folder (no absolute paths, no "..").
void check_relative_file(YamlMap& m, const std::string& key, const std::string& file) {
    fs::path p(file);
    if (file.empty() || p.is_absolute())
        m.fail(key, fmt::format("'{}' must be a path relative to the dataset folder", file));
    for (const auto& part : p)
        if (part == "..") m.fail(key, fmt::format("'{}' leaves the dataset folder", file));
}

void read_image_size(YamlMap& top, Dataset& d) {
    YamlMap image = top.map("image");
    d.width = image.required<int>("width");
    d.height = image.required<int>("height");
    d.channels = image.required<int>("channels");
    // 0 x 0 x 0: not known yet (a camera that reports its size with the first picture)
    bool unknown = d.width == 0 && d.height == 0 && d.channels == 0;
    if (d.width <= 0 && !unknown) image.fail("width", "must be positive");
    if (d.height <= 0 && !unknown) image.fail("height", "must be positive");
    if ((d.channels <= 0 || d.channels > 4) && !unknown) image.fail("channels", "must be 1 to 4");
    if (!unknown) {
        const std::string problem = image_size_problem(d.width, d.height, d.channels);
        if (!problem.empty()) image.fail("width", problem);
    }
    image.finish();
}

Sampling read_sampling(YamlMap& top) {
    YamlMap m = top.map("sampling");
    Sampling s;
    s.name = m.required<std::string>("name");
    s.views = read_direction_list(m, "views");
    s.lights = read_direction_list(m, "lights");
    if (s.pair_count() > kMaxSamplingPairs)
        m.fail("lights", fmt::format("{} views x {} lights is more than {} pairs", s.views.size(),
                                     s.lights.size(), kMaxSamplingPairs));
    m.finish();
    return s;
}

/// One item of `entries`, checked against the sampling, the image size and the pairs
/// `seen` before it (and marked there).
DatasetEntry read_entry(YamlMap& m, const Dataset& d, std::vector<bool>& seen) {
    size_t nv = d.sampling.views.size(), nl = d.sampling.lights.size();
    DatasetEntry e;
    e.view = m.required<int>("view");
    e.light = m.required<int>("light");
    if (e.view < 0 || size_t(e.view) >= nv)
        m.fail("view", fmt::format("{} is not a view id of the sampling (0..{})", e.view, nv - 1));
    if (e.light < 0 || size_t(e.light) >= nl)
        m.fail("light",
               fmt::format("{} is not a light id of the sampling (0..{})", e.light, nl - 1));
    size_t slot = size_t(e.view) * nl + size_t(e.light);
    if (seen[slot])
        m.fail("view", fmt::format("pair view {} light {} listed twice", e.view, e.light));
    seen[slot] = true;
    e.status = parse_status(m, "status");
    e.view_requested = read_angles(m, "view_requested");
    e.light_requested = read_angles(m, "light_requested");
    e.view_achieved = read_angles(m, "view_achieved");
    e.light_achieved = read_angles(m, "light_achieved");
    e.file = m.optional<std::string>("file", "");
    e.checksum = m.optional<std::string>("checksum", "");
    e.reason = m.optional<std::string>("reason", "");
    if (e.status == SampleStatus::Captured) {
        if (d.width == 0) m.fail("status", "captured, but the image size is 0 x 0");
        if (e.file.empty()) m.fail("file", "a captured entry needs a file");
        if (e.checksum.empty()) m.fail("checksum", "a captured entry needs a checksum");
    }
    if (!e.file.empty()) check_relative_file(m, "file", e.file);
    m.finish();
    return e;
}

/// `entries`: exactly one per (view, light) pair of the sampling, kept view-major.
std::vector<DatasetEntry> read_entries(YamlMap& top, const Dataset& d) {
    const std::string& source = top.source();
    size_t nl = d.sampling.lights.size();
    std::vector<DatasetEntry> slots(d.sampling.views.size() * nl);
    std::vector<bool> seen(slots.size(), false);
    YAML::Node entries = top.child("entries");
    if (!entries.IsSequence())
        throw InputError(yaml_where(source, entries), "key 'entries': expected a list");
    if (entries.size() > slots.size())
        throw InputError(yaml_where(source, entries),
                         fmt::format("key 'entries': {} entries for the sampling's {} pairs",
                                     entries.size(), slots.size()));
    std::map<std::string, std::pair<size_t, int>> file_owner;  // file -> (entry, line)
    for (size_t i = 0; i < entries.size(); ++i) {
        YamlMap m(entries[i], source, fmt::format("entries[{}]", i));
        DatasetEntry e = read_entry(m, d, seen);
        if (!e.file.empty()) {
            const int line = entries[i].Mark().line + 1;
            auto [it, fresh] = file_owner.emplace(fs::path(e.file).lexically_normal().string(),
                                                  std::pair{i, line});
            if (!fresh)
                m.fail("file", fmt::format("'{}' is also the file of entries[{}] (line {}): one "
                                           "file per pair",
                                           e.file, it->second.first, it->second.second));
        }
        size_t slot = size_t(e.view) * nl + size_t(e.light);
        slots[slot] = std::move(e);
    }
    for (size_t s = 0; s < slots.size(); ++s)
        if (!seen[s])
            throw InputError(
                yaml_where(source, entries),
                fmt::format("key 'entries': no entry for view {} light {}", s / nl, s % nl));
    return slots;
}

}  // namespace

Dataset read_dataset(const fs::path& dir) {
    fs::path file = dir / "dataset.yaml";
    std::error_code ec;
    if (!fs::is_directory(dir, ec))
        throw FileError(dir.string(), "no such dataset folder", FileProblem::Missing);
    if (!fs::exists(file, ec))
        throw FileError(dir.string(), "not a dataset folder (no dataset.yaml)",
                        FileProblem::Missing);
    YamlMap top(load_yaml_file(file), file.string(), "");

    Dataset d;
    d.dir = dir;
    std::string format = top.required<std::string>("format");
    if (format != kDatasetFormat)
        top.fail("format", fmt::format("'{}' is not {}", format, kDatasetFormat));
    d.rig_name = top.required<std::string>("rig");
    d.camera = top.required<std::string>("camera");
    d.seed = read_seed(top, "seed");
    read_image_size(top, d);
    if (top.has("summary")) top.child("summary");  // derived from the entries; not trusted
    d.sampling = read_sampling(top);
    d.entries = read_entries(top, d);
    top.finish();
    rebuild_manifest_from_journal(d);  // a capture that could not rewrite it left it behind
    return d;
}

namespace {

/// The captured entry's file, or an InputError naming the manifest when it has none.
fs::path sample_path(const Dataset& d, const DatasetEntry& e) {
    if (e.status != SampleStatus::Captured || e.file.empty())
        throw InputError((d.dir / "dataset.yaml").string(),
                         fmt::format("view {} light {} is {}, it has no image", e.view, e.light,
                                     sample_status_name(e.status)));
    return d.dir / e.file;
}

Image sized(const Dataset& d, const fs::path& path, Image img) {
    if (img.width() != d.width || img.height() != d.height || img.channels() != d.channels)
        throw InputError(path.string(),
                         fmt::format("image is {}x{}x{}, the dataset says {}x{}x{}", img.width(),
                                     img.height(), img.channels(), d.width, d.height, d.channels));
    return img;
}

}  // namespace

Image load_sample_image(const Dataset& d, const DatasetEntry& e) {
    const fs::path path = sample_path(d, e);
    return sized(d, path, read_image(path));
}

Image load_checked_sample_image(const Dataset& d, const DatasetEntry& e) {
    const fs::path path = sample_path(d, e);
    std::ifstream in(path, std::ios::binary);
    if (!in) {
        std::error_code ec;
        if (!fs::exists(path, ec))
            throw FileError(path.string(), "cannot read image: no such file", FileProblem::Missing);
        throw FileError(path.string(), fmt::format("cannot open: {}", std::strerror(errno)),
                        FileProblem::Unusable);
    }
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec)
        throw FileError(path.string(), "cannot read its size: " + ec.message(),
                        FileProblem::Unusable);
    std::string bytes(size_t(size), '\0');
    in.read(bytes.data(), std::streamsize(bytes.size()));
    if (size_t(in.gcount()) != bytes.size())
        throw FileError(path.string(), "read failed (the file shrank, or an I/O error)",
                        FileProblem::Failed);
    const std::string sum = bytes_checksum(bytes);
    if (sum != e.checksum)
        throw ChecksumMismatch(
            fmt::format("{} (view {} light {}): checksum {} differs from the "
                        "manifest's {}",
                        path.string(), e.view, e.light, sum, e.checksum));
    return sized(d, path, read_image_bytes(path, bytes));
}

}  // namespace btf
