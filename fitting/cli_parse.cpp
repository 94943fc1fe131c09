#include "fitting/cli_parse.h"

#include <fmt/format.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace btf {

namespace {

std::vector<std::string> split(const std::string& text) {
    std::vector<std::string> parts;
    std::stringstream ss(text);
    std::string part;
    while (std::getline(ss, part, ',')) parts.push_back(part);
    if (!text.empty() && text.back() == ',') parts.push_back("");
    return parts;
}

double number(const std::string& s, const std::string& option, const std::string& text) {
    size_t used = 0;
    double v = 0;
    try {
        v = std::stod(s, &used);
    } catch (const std::exception&) {
        used = 0;
    }
    if (used == 0 || used != s.size() || !std::isfinite(v))
        throw InputError(option, fmt::format("'{}' is not a number (in '{}')", s, text));
    return v;
}

}  // namespace

TuckerRanks parse_ranks(const std::string& text, const std::string& option) {
    const std::vector<std::string> parts = split(text);
    if (parts.size() < 2 || parts.size() > 3)
        throw InputError(option, fmt::format("'{}' is not V,L or V,L,P", text));
    int r[3] = {0, 0, 0};
    for (size_t i = 0; i < parts.size(); ++i) {
        const double v = number(parts[i], option, text);
        if (v < 1 || v != std::floor(v) || v > 1e6)
            throw InputError(option, fmt::format("'{}' is not a positive whole rank (in '{}')",
                                                 parts[i], text));
        r[i] = int(v);
    }
    return {r[0], r[1], r[2]};
}

Direction parse_direction(const std::string& text, const std::string& option) {
    const std::vector<std::string> parts = split(text);
    if (parts.size() != 2)
        throw InputError(option, fmt::format("'{}' is not THETA,PHI in degrees", text));
    const double theta = number(parts[0], option, text), phi = number(parts[1], option, text);
    if (theta < 0 || theta > 90)
        throw InputError(option, fmt::format("theta {} is outside 0..90 degrees", theta));
    return Direction::from_spherical(Degrees(theta), Degrees(phi));
}

}  // namespace btf
