#include "core/yaml_fields.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <map>
#include <sstream>

namespace btf {

YAML::Node load_yaml_string(const std::string& text, const std::string& source) {
    try {
        return YAML::Load(text);
    } catch (const YAML::Exception& e) {
        throw InputError(fmt::format("{}:{}", source, e.mark.line + 1),
                         "YAML syntax error: " + e.msg);
    }
}

YAML::Node load_yaml_file(const std::filesystem::path& path) {
    std::ifstream in(path);
    if (!in)
        throw FileError(
            path.string(), "cannot open file",
            std::filesystem::exists(path) ? FileProblem::Unusable : FileProblem::Missing);
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec))
        throw FileError(path.string(), "not a regular file", FileProblem::Unusable);
    const std::uintmax_t bytes = std::filesystem::file_size(path, ec);
    if (!ec && bytes > kMaxYamlFileBytes)
        throw InputError(path.string(), fmt::format("{} bytes is too large for a YAML file "
                                                    "(at most {} MiB)",
                                                    bytes, kMaxYamlFileBytes >> 20));
    std::stringstream ss;
    ss << in.rdbuf();
    return load_yaml_string(ss.str(), path.string());
}

std::string yaml_where(const std::string& source, const YAML::Node& node) {
    int line = node.Mark().line;
    if (line < 0) return source;
    return fmt::format("{}:{}", source, line + 1);
}

YamlMap::YamlMap(YAML::Node node, std::string source, std::string path)
    : node_(std::move(node)), source_(std::move(source)), path_(std::move(path)) {
    if (!node_.IsMap())
        throw InputError(yaml_where(source_, node_),
                         fmt::format("'{}' must be a mapping", path_.empty() ? "document" : path_));
    // yaml-cpp keeps every duplicate and node_[key] finds the first: a second value would be
    // silently ignored. Keys must also be plain scalars for the lookups below.
    std::map<std::string, int> first_line;
    for (const auto& kv : node_) {
        if (!kv.first.IsScalar())
            throw InputError(yaml_where(source_, kv.first),
                             fmt::format("a key of '{}' is {}, not a plain name",
                                         path_.empty() ? "document" : path_,
                                         kv.first.IsMap() ? "a mapping" : "a list"));
        const std::string& k = kv.first.Scalar();
        const int line = kv.first.Mark().line + 1;
        auto [it, fresh] = first_line.emplace(k, line);
        if (!fresh)
            throw InputError(
                yaml_where(source_, kv.first),
                fmt::format("key '{}' given twice (first at line {})", key_path(k), it->second));
    }
}

bool YamlMap::has(const std::string& key) const {
    return bool(node_[key]);
}

std::string YamlMap::key_path(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
}

void YamlMap::fail(const std::string& key, const std::string& what) const {
    YAML::Node n = has(key) ? node_[key] : node_;
    throw InputError(yaml_where(source_, n), fmt::format("key '{}': {}", key_path(key), what));
}

YAML::Node YamlMap::child(const std::string& key) {
    if (!has(key)) fail(key, "missing required key");
    read_.insert(key);
    return node_[key];
}

YamlMap YamlMap::map(const std::string& key) {
    return YamlMap(child(key), source_, key_path(key));
}

namespace {
std::string number_text(double v) {
    return fmt::format("{:g}", v);
}
}  // namespace

double YamlMap::number(const std::string& key, double lo, double hi) {
    const double v = required<double>(key);
    if (!(v >= lo && v <= hi))
        fail(key, fmt::format("{} is outside [{}, {}]", number_text(v), number_text(lo),
                              number_text(hi)));
    return v;
}

double YamlMap::number_or(const std::string& key, double fallback, double lo, double hi) {
    return has(key) ? number(key, lo, hi) : fallback;
}

int YamlMap::integer(const std::string& key, int lo, int hi) {
    const int v = required<int>(key);
    if (v < lo || v > hi) fail(key, fmt::format("{} is outside [{}, {}]", v, lo, hi));
    return v;
}

int YamlMap::integer_or(const std::string& key, int fallback, int lo, int hi) {
    return has(key) ? integer(key, lo, hi) : fallback;
}

std::vector<std::string> YamlMap::keys() const {
    std::vector<std::string> out;
    for (const auto& kv : node_) out.push_back(kv.first.Scalar());
    return out;
}

void YamlMap::finish() const {
    for (const auto& kv : node_) {
        const std::string& k = kv.first.Scalar();
        if (!read_.count(k))
            throw InputError(yaml_where(source_, kv.first),
                             fmt::format("unknown key '{}'", key_path(k)));
    }
}

namespace {
[[noreturn]] void type_error(const YAML::Node& node, const std::string& source,
                             const std::string& key, const char* expected) {
    std::string got = node.IsScalar()     ? "'" + node.Scalar() + "'"
                      : node.IsMap()      ? "a mapping"
                      : node.IsSequence() ? "a list"
                                          : "nothing";
    throw InputError(yaml_where(source, node),
                     fmt::format("key '{}': expected {}, got {}", key, expected, got));
}
}  // namespace

template <>
double yaml_as<double>(const YAML::Node& node, const std::string& source, const std::string& key) {
    if (!node.IsScalar()) type_error(node, source, key, "a number");
    double v;
    try {
        v = node.as<double>();
    } catch (const YAML::Exception&) {
        type_error(node, source, key, "a number");
    }
    if (!std::isfinite(v)) type_error(node, source, key, "a finite number");
    return v;
}

template <>
int yaml_as<int>(const YAML::Node& node, const std::string& source, const std::string& key) {
    if (!node.IsScalar()) type_error(node, source, key, "an integer");
    try {
        return node.as<int>();
    } catch (const YAML::Exception&) {
        type_error(node, source, key, "an integer");
    }
}

template <>
bool yaml_as<bool>(const YAML::Node& node, const std::string& source, const std::string& key) {
    if (!node.IsScalar()) type_error(node, source, key, "true or false");
    try {
        return node.as<bool>();
    } catch (const YAML::Exception&) {
        type_error(node, source, key, "true or false");
    }
}

namespace {
/// True for valid UTF-8 without NUL: text that every writer (YAML, journal, EXR headers)
/// keeps as it is, so that what is read is what is written back.
bool is_plain_text(const std::string& s) {
    for (size_t i = 0; i < s.size();) {
        const auto c = static_cast<unsigned char>(s[i]);
        if (c < 0x80) {
            if (c == 0) return false;
            ++i;
            continue;
        }
        const int extra = c >= 0xc2 && c <= 0xdf   ? 1
                          : c >= 0xe0 && c <= 0xef ? 2
                          : c >= 0xf0 && c <= 0xf4 ? 3
                                                   : -1;
        if (extra < 0 || i + size_t(extra) >= s.size()) return false;
        for (int k = 1; k <= extra; ++k)
            if ((static_cast<unsigned char>(s[i + size_t(k)]) & 0xc0) != 0x80) return false;
        i += size_t(extra) + 1;
    }
    return true;
}
}  // namespace

template <>
std::string yaml_as<std::string>(const YAML::Node& node, const std::string& source,
                                 const std::string& key) {
    if (!node.IsScalar()) type_error(node, source, key, "a string");
    if (!is_plain_text(node.Scalar()))
        throw InputError(yaml_where(source, node),
                         fmt::format("key '{}': not text (invalid UTF-8 or a NUL byte)", key));
    return node.Scalar();
}

}  // namespace btf
