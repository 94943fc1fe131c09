#include "core/yaml_fields.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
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

std::vector<std::string> YamlMap::keys() const {
    std::vector<std::string> out;
    for (const auto& kv : node_) out.push_back(kv.first.as<std::string>());
    return out;
}

void YamlMap::finish() const {
    for (const auto& kv : node_) {
        std::string k = kv.first.as<std::string>();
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

template <>
std::string yaml_as<std::string>(const YAML::Node& node, const std::string& source,
                                 const std::string& key) {
    if (!node.IsScalar()) type_error(node, source, key, "a string");
    return node.Scalar();
}

}  // namespace btf
