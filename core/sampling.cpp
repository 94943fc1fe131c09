#include "core/sampling.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/yaml_fields.h"

namespace btf {

namespace {

void check_ring(const Ring& r) {
    if (!(r.theta.value >= 0 && r.theta.value < 90))
        throw InputError("sampling",
                         fmt::format("ring theta {} outside [0, 90) degrees", r.theta.value));
    if (r.count < 1 || r.count > kMaxRingCount)
        throw InputError("sampling", fmt::format("ring at theta {} has count {} (1..{})",
                                                 r.theta.value, r.count, kMaxRingCount));
    if (r.theta.value == 0 && r.count != 1)
        throw InputError("sampling",
                         fmt::format("ring at theta 0 must hold 1 direction, not {}", r.count));
    if (!std::isfinite(r.phi_offset.value))
        throw InputError("sampling", fmt::format("ring at theta {} has phi offset {}",
                                                 r.theta.value, r.phi_offset.value));
}

std::vector<SampleDirection> number_rings(const std::vector<Ring>& rings) {
    long total = 0;
    for (const Ring& r : rings) total += r.count;
    if (total > kMaxSamplingDirections)
        throw InputError("sampling",
                         fmt::format("{} directions; at most {}", total, kMaxSamplingDirections));
    std::vector<SampleDirection> out;
    for (const Ring& r : rings)
        for (const Direction& d : ring_directions(r)) out.push_back({int(out.size()), d});
    return out;
}

std::vector<Ring> parse_rings(YamlMap& doc, const std::string& key) {
    YAML::Node list = doc.child(key);
    std::string path = doc.key_path(key);
    if (!list.IsSequence() || list.size() == 0)
        throw InputError(yaml_where(doc.source(), list),
                         fmt::format("key '{}': expected a non-empty list of rings", path));
    std::vector<Ring> rings;
    long total = 0;
    for (size_t i = 0; i < list.size(); ++i) {
        YamlMap m(list[i], doc.source(), fmt::format("{}[{}]", path, i));
        Ring r;
        r.theta = Degrees(m.required<double>("theta_deg"));
        r.count = m.required<int>("count");
        r.phi_offset = Degrees(m.number_or("phi_offset_deg", 0.0, -360, 360));
        m.finish();
        if (!(r.theta.value >= 0 && r.theta.value < 90))
            m.fail("theta_deg", fmt::format("{} is outside [0, 90)", r.theta.value));
        if (r.count < 1) m.fail("count", fmt::format("{} must be at least 1", r.count));
        if (r.count > kMaxRingCount)
            m.fail("count",
                   fmt::format("{} is more than {} directions in a ring", r.count, kMaxRingCount));
        if (r.theta.value == 0 && r.count != 1)
            m.fail("count", fmt::format("a ring at theta 0 holds 1 direction, not {}", r.count));
        total += r.count;
        if (total > kMaxSamplingDirections)
            m.fail("count", fmt::format("the rings of '{}' hold {} directions so far; at most {}",
                                        path, total, kMaxSamplingDirections));
        rings.push_back(r);
    }
    return rings;
}

Sampling sampling_from_node(const YAML::Node& node, const std::string& source,
                            const std::string& default_name) {
    YamlMap doc(node, source, "");
    std::string name = doc.optional<std::string>("name", default_name);
    std::vector<Ring> views = parse_rings(doc, "views");
    std::vector<Ring> lights = parse_rings(doc, "lights");
    doc.finish();
    return make_ring_sampling(name, views, lights);
}

/// Distinct elevations (degrees, ascending) of a set of directions.
std::vector<double> ring_elevations(const std::vector<SampleDirection>& dirs) {
    std::vector<double> t;
    for (const auto& d : dirs) {
        const double th = d.direction.theta_deg().value;
        if (std::none_of(t.begin(), t.end(), [&](double x) { return std::abs(x - th) < 0.5; }))
            t.push_back(th);
    }
    std::sort(t.begin(), t.end());
    return t;
}

/// At most n of the directions, evenly picked, renumbered from 0.
std::vector<SampleDirection> evenly_picked(std::vector<SampleDirection> v, size_t n) {
    if (v.size() > n) {
        std::vector<SampleDirection> out;
        for (size_t i = 0; i < n; ++i) out.push_back(v[i * v.size() / n]);
        v = std::move(out);
    }
    for (size_t i = 0; i < v.size(); ++i) v[i].id = int(i);
    return v;
}

}  // namespace

std::vector<Direction> ring_directions(const Ring& ring) {
    check_ring(ring);
    std::vector<Direction> out;
    for (int k = 0; k < ring.count; ++k) {
        double phi = wrap_degrees_360(ring.phi_offset.value + 360.0 * k / ring.count);
        out.push_back(Direction::from_spherical(ring.theta, Degrees(phi)));
    }
    return out;
}

Sampling make_ring_sampling(std::string name, const std::vector<Ring>& views,
                            const std::vector<Ring>& lights) {
    Sampling s;
    s.name = std::move(name);
    s.views = number_rings(views);
    s.lights = number_rings(lights);
    if (s.pair_count() > kMaxSamplingPairs)
        throw InputError("sampling",
                         fmt::format("{} views x {} lights is more than {} pairs", s.views.size(),
                                     s.lights.size(), kMaxSamplingPairs));
    return s;
}

std::vector<std::string> sampling_preset_names() {
    return {"tensortextures-777", "bonn-81"};
}

RingLists sampling_preset_rings(const std::string& name) {
    auto D = [](double v) { return Degrees(v); };
    if (name == "tensortextures-777") {
        return {{{D(0), 1, D(0)},
                 {D(15), 6, D(0)},
                 {D(30), 6, D(30)},
                 {D(45), 8, D(0)},
                 {D(60), 8, D(22.5)},
                 {D(75), 8, D(0)}},
                {{D(0), 1, D(0)}, {D(25), 4, D(45)}, {D(50), 8, D(0)}, {D(75), 8, D(22.5)}}};
    }
    if (name == "bonn-81") {
        std::vector<Ring> rings = {{D(0), 1, D(0)},   {D(15), 6, D(0)},  {D(30), 12, D(0)},
                                   {D(45), 18, D(0)}, {D(60), 20, D(0)}, {D(75), 24, D(0)}};
        return {rings, rings};
    }
    throw InputError(
        "sampling '" + name + "'",
        fmt::format("unknown preset (known: {})", fmt::join(sampling_preset_names(), ", ")));
}

Sampling parse_sampling_yaml(const std::string& text, const std::string& source) {
    return sampling_from_node(load_yaml_string(text, source), source,
                              std::filesystem::path(source).stem().string());
}

Sampling load_sampling(const std::string& name_or_file) {
    for (const std::string& preset : sampling_preset_names()) {
        if (name_or_file == preset) {
            RingLists r = sampling_preset_rings(preset);
            return make_ring_sampling(preset, r.views, r.lights);
        }
    }
    if (!std::filesystem::is_regular_file(name_or_file))
        throw InputError("sampling '" + name_or_file + "'",
                         fmt::format("neither a preset ({}) nor a readable file",
                                     fmt::join(sampling_preset_names(), ", ")));
    return sampling_from_node(load_yaml_file(name_or_file), name_or_file,
                              std::filesystem::path(name_or_file).stem().string());
}

std::vector<Ring> between_rings(const std::vector<SampleDirection>& directions, int count,
                                Degrees phase) {
    const std::vector<double> t = ring_elevations(directions);
    std::vector<Ring> rings;
    for (size_t i = 0; i + 1 < t.size(); ++i)
        rings.push_back({Degrees((t[i] + t[i + 1]) / 2), count,
                         Degrees(phase.value + 360.0 / count * 0.37 * double(i))});
    if (rings.empty())  // a single ring: halfway up to it
        rings.push_back(
            {Degrees(std::max(5.0, t.empty() ? 30.0 : t[0] / 2)), count, Degrees(phase)});
    return rings;
}

Sampling heldout_sampling(const Sampling& s) {
    const int view_count = 3, light_count = 2;
    const Sampling rings =
        make_ring_sampling("heldout", between_rings(s.views, view_count, Degrees(17)),
                           between_rings(s.lights, light_count, Degrees(41)));
    Sampling h;
    h.name = "heldout";
    h.views = evenly_picked(rings.views, 4 * view_count);
    h.lights = evenly_picked(rings.lights, 3 * light_count);
    return h;
}

}  // namespace btf
