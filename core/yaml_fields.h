// Strict YAML reading for btfkit's config files (rig, sampling, schedule, surfaces):
// every error names file:line and the key, and a key nobody read is an error, not silence.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "core/error.h"

namespace btf {

/// The largest YAML file btfkit reads (a bonn-81 manifest is about 3 MB): a bigger one is
/// an InputError before it is read.
inline constexpr std::uintmax_t kMaxYamlFileBytes = 256u << 20;

/// Parses a YAML file; a missing or unreadable file is a FileError, a syntax error (or a file
/// over kMaxYamlFileBytes) an InputError with file:line.
YAML::Node load_yaml_file(const std::filesystem::path& path);
/// Parses YAML text; `source` names it in messages.
YAML::Node load_yaml_string(const std::string& text, const std::string& source);

/// "file:line" for a node (lines counted from 1).
std::string yaml_where(const std::string& source, const YAML::Node& node);

/// A strict view of one YAML mapping. Read keys with required()/optional()/child(), then
/// call finish(): any key not read is reported as unknown.
class YamlMap {
  public:
    /// `source` is the file name; `path` the dotted key path for messages ("rig.axes").
    /// InputError if the node is not a mapping, a key is not a plain scalar, or a key is
    /// given twice (naming both lines).
    YamlMap(YAML::Node node, std::string source, std::string path);

    bool has(const std::string& key) const;
    template <class T>
    T required(const std::string& key);
    template <class T>
    T optional(const std::string& key, T fallback);
    /// A required child node of any kind (marks the key as read).
    YAML::Node child(const std::string& key);
    /// A required child mapping, strict in turn.
    YamlMap map(const std::string& key);
    /// A required number in [lo, hi]; otherwise "file:line: key 'a.b': V is outside [lo, hi]".
    double number(const std::string& key, double lo, double hi);
    /// An optional number in [lo, hi] (`fallback` when absent).
    double number_or(const std::string& key, double fallback, double lo, double hi);
    /// A required whole number in [lo, hi].
    int integer(const std::string& key, int lo, int hi);
    /// An optional whole number in [lo, hi] (`fallback` when absent).
    int integer_or(const std::string& key, int fallback, int lo, int hi);
    /// Keys of this mapping in file order.
    std::vector<std::string> keys() const;
    /// Throws InputError for the first key that was never read.
    void finish() const;

    const YAML::Node& node() const { return node_; }
    const std::string& source() const { return source_; }
    std::string key_path(const std::string& key) const;
    /// Error at this key: "file:line: key 'a.b': what".
    [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  private:
    YAML::Node node_;
    std::string source_, path_;
    std::set<std::string> read_;
};

/// Converts a scalar node, with an error naming file:line and the key on a wrong type.
template <class T>
T yaml_as(const YAML::Node& node, const std::string& source, const std::string& key);

template <class T>
T YamlMap::required(const std::string& key) {
    if (!has(key)) fail(key, "missing required key");
    read_.insert(key);
    return yaml_as<T>(node_[key], source_, key_path(key));
}

template <class T>
T YamlMap::optional(const std::string& key, T fallback) {
    if (!has(key)) return fallback;
    read_.insert(key);
    return yaml_as<T>(node_[key], source_, key_path(key));
}

}  // namespace btf
