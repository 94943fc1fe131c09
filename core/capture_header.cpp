#include "core/capture_header.h"

#include <fmt/format.h>

#include <charconv>
#include <climits>

#include "core/error.h"

namespace btf {

namespace {

const AttributeValue& field(const ImageAttributes& a, const std::string& name,
                            const std::string& where) {
    auto it = a.find(name);
    if (it == a.end()) throw InputError(where, fmt::format("attribute '{}' is missing", name));
    return it->second;
}

double number_field(const ImageAttributes& a, const std::string& name, const std::string& where) {
    const AttributeValue& v = field(a, name, where);
    if (const double* d = std::get_if<double>(&v)) return *d;
    if (const int* i = std::get_if<int>(&v)) return *i;
    throw InputError(where, fmt::format("attribute '{}': expected a number", name));
}

Direction direction_field(const ImageAttributes& a, const std::string& name,
                          const std::string& where) {
    return Direction::from_spherical(Degrees(number_field(a, name + "_theta_deg", where)),
                                     Degrees(number_field(a, name + "_phi_deg", where)));
}

/// An id under its name, or under the older name datasets used.
std::optional<int> id_field(const ImageAttributes& a, const std::string& name,
                            const std::string& old_name, const std::string& where) {
    for (const std::string& n : {name, old_name}) {
        auto it = a.find(n);
        if (it == a.end()) continue;
        if (const int* i = std::get_if<int>(&it->second)) return *i;
        throw InputError(where, fmt::format("attribute '{}': expected an integer", n));
    }
    return std::nullopt;
}

uint64_t seed_field(const ImageAttributes& a, const std::string& where) {
    const AttributeValue& v = field(a, "btf:seed", where);
    if (const int* i = std::get_if<int>(&v); i && *i >= 0) return uint64_t(*i);
    if (const std::string* s = std::get_if<std::string>(&v))
        if (std::optional<uint64_t> seed = parse_seed(*s)) return *seed;
    throw InputError(where, "attribute 'btf:seed': expected an unsigned 64-bit integer");
}

}  // namespace

std::optional<uint64_t> parse_seed(std::string_view text) {
    uint64_t seed = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seed);
    if (ec != std::errc() || end != text.data() + text.size() || text.empty()) return std::nullopt;
    return seed;
}

void add_direction_attributes(ImageAttributes& a, const std::string& name, const Direction& d) {
    a["btf:" + name + "_theta_deg"] = d.theta_deg().value;
    a["btf:" + name + "_phi_deg"] = d.phi_deg().value;
}

void add_capture_header(ImageAttributes& a, const CaptureHeader& h) {
    if (h.view_id) a["btf:view_id"] = *h.view_id;
    if (h.light_id) a["btf:light_id"] = *h.light_id;
    add_direction_attributes(a, "view", h.view);
    add_direction_attributes(a, "light", h.light);
    // EXR attributes have no 64-bit integer: the common small seeds stay numbers.
    if (h.seed <= uint64_t(INT_MAX))
        a["btf:seed"] = int(h.seed);
    else
        a["btf:seed"] = fmt::format("{}", h.seed);
}

CaptureHeader read_capture_header(const ImageAttributes& a, const std::string& where) {
    CaptureHeader h;
    h.view_id = id_field(a, "btf:view_id", "btf:view", where);
    h.light_id = id_field(a, "btf:light_id", "btf:light", where);
    h.view = direction_field(a, "btf:view", where);
    h.light = direction_field(a, "btf:light", where);
    h.seed = seed_field(a, where);
    return h;
}

}  // namespace btf
