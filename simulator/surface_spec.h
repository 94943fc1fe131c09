// SurfaceSpec: a surface named with parameters, from a spec string ("vgroove:slope_deg=45,
// period=16") or a YAML mapping ({type: vgroove, slope_deg: 45}), read strictly: a missing,
// mistyped, out-of-range or unknown parameter is an InputError naming the key.
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

namespace btf {

class SurfaceSpec {
  public:
    /// Parses "name" or "name:key=value,key=value".
    static SurfaceSpec parse(const std::string& text);
    /// Reads a YAML mapping with key `type` and the parameters as further keys; `source` is
    /// the file name (file paths in it are taken relative to its folder).
    static SurfaceSpec from_yaml_file(const std::filesystem::path& path);

    const std::string& name() const { return name_; }

    /// Parameter readers: `fallback` when absent; the value must lie in [lo, hi].
    double number(const std::string& key, double fallback, double lo, double hi);
    int integer(const std::string& key, int fallback, int lo, int hi);
    /// A text parameter ("" when absent and no fallback).
    std::string text(const std::string& key, const std::string& fallback = "");
    /// Whether the parameter is given (optional parameters then stay out of canonical()).
    bool has(const std::string& key) const { return find(key) != nullptr; }
    /// A file parameter, resolved against the YAML file's folder; empty when absent.
    std::filesystem::path file(const std::string& key);
    /// Throws InputError for any parameter that no reader asked for.
    void finish() const;

    /// The canonical spec: name and every parameter read, defaults included, in read order.
    std::string canonical() const;
    /// Error at a parameter: "<where>: key '<key>': <what>".
    [[noreturn]] void fail(const std::string& key, const std::string& what) const;

  private:
    struct Param {
        std::string key, value, where;
    };
    const Param* find(const std::string& key) const;
    void record(const std::string& key, const std::string& value);
    template <class T>
    T parse_value(const std::string& key, T fallback, T lo, T hi, const char* kind);

    std::string name_, where_;
    std::filesystem::path base_dir_;
    std::vector<Param> params_;
    std::set<std::string> read_;
    std::vector<std::pair<std::string, std::string>> used_;
};

}  // namespace btf
