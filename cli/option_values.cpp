#include "cli/option_values.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <vector>

namespace btf::cli {

namespace {

std::vector<std::string_view> split_commas(std::string_view text) {
    std::vector<std::string_view> parts;
    for (;;) {
        const size_t comma = text.find(',');
        parts.push_back(text.substr(0, comma));
        if (comma == std::string_view::npos) return parts;
        text.remove_prefix(comma + 1);
    }
}

/// The whole of `text` as a finite number, if it is one.
bool read_number(std::string_view text, double& value) {
    if (!text.empty() && text.front() == '+') text.remove_prefix(1);
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    return !text.empty() && ec == std::errc() && end == text.data() + text.size() &&
           std::isfinite(value);
}

[[noreturn]] void not_a(std::string_view option, std::string_view text, std::string_view what) {
    throw InputError(std::string(option), fmt::format("\"{}\" is not {}", text, what));
}

/// Numbers as "1e+308" reads badly in a message; "{:g}" keeps 30 as "30".
std::string number_text(double v) {
    return fmt::format("{:g}", v);
}

std::string range_text(Bound low, Bound high) {
    return fmt::format("{}{}, {}{}", low.open ? '(' : '[', number_text(low.value),
                       number_text(high.value), high.open ? ')' : ']');
}

bool within(double v, Bound low, Bound high) {
    return (low.open ? v > low.value : v >= low.value) &&
           (high.open ? v < high.value : v <= high.value);
}

}  // namespace

std::pair<int, int> parse_image_size(std::string_view option, std::string_view text) {
    const size_t x = text.find('x');
    double v[2] = {0, 0};
    if (x == std::string_view::npos || !read_number(text.substr(0, x), v[0]) ||
        !read_number(text.substr(x + 1), v[1]) || v[0] != std::floor(v[0]) ||
        v[1] != std::floor(v[1]))
        not_a(option, text, "WIDTHxHEIGHT in pixels");
    for (double d : v) check_range(option, d, {1}, {16384});
    return {int(v[0]), int(v[1])};
}

Direction parse_direction(std::string_view option, std::string_view text) {
    const std::vector<std::string_view> parts = split_commas(text);
    double theta = 0, phi = 0;
    if (parts.size() != 2 || !read_number(parts[0], theta) || !read_number(parts[1], phi))
        not_a(option, text, "THETA,PHI in degrees");
    const Bound zero{0}, horizon{90}, turn_down{-360}, turn_up{360};
    if (!within(theta, zero, horizon))
        throw InputError(std::string(option),
                         fmt::format("\"{}\": theta {} is outside {} degrees", text,
                                     number_text(theta), range_text(zero, horizon)));
    if (!within(phi, turn_down, turn_up))
        throw InputError(std::string(option),
                         fmt::format("\"{}\": phi {} is outside {} degrees", text, number_text(phi),
                                     range_text(turn_down, turn_up)));
    return Direction::from_spherical(Degrees(theta), Degrees(phi));
}

TuckerRanks parse_ranks(std::string_view option, std::string_view text) {
    const std::vector<std::string_view> parts = split_commas(text);
    constexpr const char* kShape = "V,L or V,L,P (positive whole ranks)";
    if (parts.size() < 2 || parts.size() > 3) not_a(option, text, kShape);
    int r[3] = {0, 0, 0};
    for (size_t i = 0; i < parts.size(); ++i) {
        const auto [end, ec] =
            std::from_chars(parts[i].data(), parts[i].data() + parts[i].size(), r[i]);
        if (parts[i].empty() || ec != std::errc() || end != parts[i].data() + parts[i].size() ||
            r[i] < 1)
            not_a(option, text, kShape);
    }
    return {r[0], r[1], r[2]};
}

std::vector<TuckerRanks> parse_rank_grid(std::string_view option, std::string_view text) {
    std::vector<TuckerRanks> grid;
    size_t i = 0;
    while (i < text.size()) {
        const size_t end = text.find_first_of("; ", i);
        const std::string_view item =
            text.substr(i, end == std::string_view::npos ? text.npos : end - i);
        if (!item.empty()) {
            const TuckerRanks r = parse_ranks(option, item);
            grid.push_back(r);
        }
        if (end == std::string_view::npos) break;
        i = end + 1;
    }
    if (grid.empty()) not_a(option, text, "ranks V,L or V,L,P (pixel) separated by spaces or ';'");
    return grid;
}

std::pair<std::string, std::string> parse_name_address(std::string_view option,
                                                       std::string_view text) {
    const size_t eq = text.find('=');
    if (eq == std::string_view::npos || eq == 0 || eq + 1 == text.size())
        not_a(option, text, "NAME=ADDRESS");
    return {std::string(text.substr(0, eq)), std::string(text.substr(eq + 1))};
}

double check_range(std::string_view option, double value, Bound low, Bound high) {
    if (!std::isfinite(value) || !within(value, low, high))
        throw InputError(std::string(option), fmt::format("{} is outside {}", number_text(value),
                                                          range_text(low, high)));
    return value;
}

}  // namespace btf::cli
