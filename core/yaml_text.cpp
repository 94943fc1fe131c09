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

std::string yaml_fixed(double v, int decimals) {
    if (!std::isfinite(v)) return yaml_number(v);
    std::string s = fmt::format("{:.{}f}", v, decimals);
    if (s.find('.') != std::string::npos) {
        s.erase(s.find_last_not_of('0') + 1);
        if (s.back() == '.') s.pop_back();
    }
    return s == "-0" ? "0" : s;
}

std::string yaml_angle(double deg) {
    return yaml_fixed(deg, 6);
}

std::string yaml_seconds(double s) {
    return yaml_fixed(s, 3);
}

}  // namespace btf
