#include "simulator/surface_spec.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "core/error.h"
#include "core/yaml_fields.h"

namespace btf {

namespace {
std::string trim(const std::string& s) {
    size_t b = s.find_first_not_of(" \t"), e = s.find_last_not_of(" \t");
    return b == std::string::npos ? std::string() : s.substr(b, e - b + 1);
}
}  // namespace

SurfaceSpec SurfaceSpec::parse(const std::string& text) {
    SurfaceSpec spec;
    spec.where_ = fmt::format("surface '{}'", text);
    size_t colon = text.find(':');
    spec.name_ = trim(text.substr(0, colon));
    if (spec.name_.empty()) throw InputError(spec.where_, "missing surface name before ':'");
    if (colon == std::string::npos) return spec;
    std::string rest = text.substr(colon + 1);
    size_t pos = 0;
    while (pos <= rest.size()) {
        size_t comma = rest.find(',', pos);
        std::string item =
            trim(rest.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos));
        pos = comma == std::string::npos ? rest.size() + 1 : comma + 1;
        if (item.empty()) continue;
        size_t eq = item.find('=');
        if (eq == std::string::npos)
            throw InputError(spec.where_, fmt::format("parameter '{}' is not key=value", item));
        std::string key = trim(item.substr(0, eq)), value = trim(item.substr(eq + 1));
        if (key.empty())
            throw InputError(spec.where_, fmt::format("parameter '{}' has no key", item));
        if (spec.find(key)) spec.fail(key, "given twice");
        spec.params_.push_back({key, value, spec.where_});
    }
    return spec;
}

SurfaceSpec SurfaceSpec::from_yaml_file(const std::filesystem::path& path) {
    std::string source = path.string();
    YamlMap map(load_yaml_file(path), source, "");
    SurfaceSpec spec;
    spec.where_ = source;
    spec.base_dir_ = path.parent_path();
    spec.name_ = map.required<std::string>("type");
    for (const std::string& key : map.keys()) {
        if (key == "type") continue;
        YAML::Node node = map.child(key);
        std::string value = yaml_as<std::string>(node, source, key);
        spec.params_.push_back({key, value, yaml_where(source, node)});
    }
    map.finish();
    return spec;
}

const SurfaceSpec::Param* SurfaceSpec::find(const std::string& key) const {
    for (const Param& p : params_)
        if (p.key == key) return &p;
    return nullptr;
}

void SurfaceSpec::fail(const std::string& key, const std::string& what) const {
    const Param* p = find(key);
    throw InputError(p ? p->where : where_, fmt::format("key '{}': {}", key, what));
}

void SurfaceSpec::record(const std::string& key, const std::string& value) {
    read_.insert(key);
    used_.emplace_back(key, value);
}

template <class T>
T SurfaceSpec::parse_value(const std::string& key, T fallback, T lo, T hi, const char* kind) {
    const Param* p = find(key);
    T v = fallback;
    if (p) {
        const std::string& s = p->value;
        auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
        bool finite = true;
        if constexpr (std::is_floating_point_v<T>) finite = std::isfinite(v);
        if (s.empty() || ec != std::errc() || end != s.data() + s.size() || !finite)
            fail(key, fmt::format("'{}' is not {}", s, kind));
    }
    if (!(v >= lo && v <= hi)) fail(key, fmt::format("{} is outside [{}, {}]", v, lo, hi));
    record(key, fmt::format("{}", v));
    return v;
}

double SurfaceSpec::number(const std::string& key, double fallback, double lo, double hi) {
    return parse_value(key, fallback, lo, hi, "a finite number");
}

int SurfaceSpec::integer(const std::string& key, int fallback, int lo, int hi) {
    return parse_value(key, fallback, lo, hi, "an integer");
}

std::string SurfaceSpec::text(const std::string& key, const std::string& fallback) {
    const Param* p = find(key);
    std::string v = p ? p->value : fallback;
    if (p || !fallback.empty())
        record(key, v);
    else
        read_.insert(key);
    return v;
}

std::filesystem::path SurfaceSpec::file(const std::string& key) {
    std::string v = text(key);
    if (v.empty()) return {};
    std::filesystem::path path(v);
    if (path.is_relative() && !base_dir_.empty()) path = base_dir_ / path;
    return path;
}

void SurfaceSpec::finish() const {
    for (const Param& p : params_) {
        if (read_.count(p.key)) continue;
        std::string known;
        for (const std::string& k : read_) known += (known.empty() ? "" : ", ") + k;
        throw InputError(p.where, fmt::format("unknown key '{}' for surface '{}' (known: {})",
                                              p.key, name_, known.empty() ? "none" : known));
    }
}

std::string SurfaceSpec::canonical() const {
    std::string out = name_;
    for (size_t i = 0; i < used_.size(); ++i)
        out += fmt::format("{}{}={}", i == 0 ? ":" : ",", used_[i].first, used_[i].second);
    return out;
}

}  // namespace btf
