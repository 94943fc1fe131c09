// The one parser for the values the btf commands take as text: directions, ranks,
// NAME=ADDRESS pairs, numbers in a range. Every error is an InputError in one shape, naming
// the option and the value: `--view: "30,abc" is not THETA,PHI in degrees`.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/direction.h"
#include "core/error.h"
#include "fitting/tucker.h"

namespace btf::cli {

/// The seed every command uses unless --seed says otherwise.
inline constexpr uint64_t kDefaultSeed = 1;

/// "THETA,PHI" in degrees: θ in [0, 90], φ in [-360, 360].
Direction parse_direction(std::string_view option, std::string_view text);

/// "V,L" or "V,L,P": positive whole ranks (view, light, optionally pixel).
TuckerRanks parse_ranks(std::string_view option, std::string_view text);

/// Rank pairs "V,L V,L ..." (separated by spaces or ';'), at least one, no pixel ranks.
std::vector<TuckerRanks> parse_rank_grid(std::string_view option, std::string_view text);

/// "NAME=ADDRESS", both parts non-empty.
std::pair<std::string, std::string> parse_name_address(std::string_view option,
                                                       std::string_view text);

/// "WIDTHxHEIGHT" in pixels, each a whole number in [1, 16384].
std::pair<int, int> parse_image_size(std::string_view option, std::string_view text);

/// Bounds for check_range; `open` excludes the bound itself.
struct Bound {
    double value;
    bool open = false;
};

/// `value` if it is finite and within [low, high] (or the open ends given); otherwise an
/// InputError `--energy: 1.5 is outside (0, 1]`.
double check_range(std::string_view option, double value, Bound low, Bound high);

/// Runs `f`, naming `option` in front of any InputError it throws: a library's error in its
/// own terms ("ranks (40, 8): view rank 40 exceeds the 37 views") becomes the option's.
template <class F>
decltype(auto) for_option(std::string_view option, F&& f) {
    try {
        return f();
    } catch (const InputError& e) {
        throw InputError(std::string(option), e.what());
    }
}

}  // namespace btf::cli
