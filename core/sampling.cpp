#include "core/sampling.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>

#include "core/error.h"
#include "core/yaml_fields.h"

namespace btf {

namespace {

void check_ring(const Ring& r) {
    if (!(r.theta.value >= 0 && r.theta.value < 90))
        throw Error(fmt::format("ring theta {} outside [0, 90) degrees", r.theta.value));
    if (r.count < 1)
        throw Error(fmt::format("ring at theta {} has count {} < 1", r.theta.value, r.count));
    if (r.theta.value == 0 && r.count != 1)
        throw Error(fmt::format("ring at theta 0 must hold 1 direction, not {}", r.count));
}

std::vector<SampleDirection> number_rings(const std::vector<Ring>& rings) {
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
    for (size_t i = 0; i < list.size(); ++i) {
        YamlMap m(list[i], doc.source(), fmt::format("{}[{}]", path, i));
        Ring r;
        r.theta = Degrees(m.required<double>("theta_deg"));
        r.count = m.required<int>("count");
        r.phi_offset = Degrees(m.optional<double>("phi_offset_deg", 0.0));
        m.finish();
        if (!(r.theta.value >= 0 && r.theta.value < 90))
            m.fail("theta_deg", fmt::format("{} is outside [0, 90)", r.theta.value));
        if (r.count < 1) m.fail("count", fmt::format("{} must be at least 1", r.count));
        if (r.theta.value == 0 && r.count != 1)
            m.fail("count", fmt::format("a ring at theta 0 holds 1 direction, not {}", r.count));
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

}  // namespace btf
