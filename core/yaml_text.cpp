#include "core/yaml_text.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cmath>

namespace btf {

std::string yaml_quoted(const std::string& s) {
    YAML::Emitter e;
    e << YAML::DoubleQuoted << s;
    return e.c_str();
}

std::string yaml_number(double v) {
    if (v == 0) return "0";  // no "-0"
    return fmt::format("{}", v);
}

std::string yaml_angle(double deg) {
    return yaml_number(std::round(deg * 1e9) / 1e9);
}

}  // namespace btf
