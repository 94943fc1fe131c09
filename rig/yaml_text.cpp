#include "rig/yaml_text.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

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

}  // namespace btf
