// Byte sizes on the command line: "4G", "512M", "1.5GiB", "800000000" (--memory budgets).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace btf::cli {

/// A positive size with an optional K, M, G or T suffix (powers of 1024; "B", "iB" allowed):
/// InputError `--memory: "4X" is not a size such as 4G or 512M` otherwise.
size_t parse_byte_size(std::string_view option, std::string_view text);

/// "3.2 GB"-style text for messages (powers of 1000).
std::string byte_size_text(double bytes);

}  // namespace btf::cli
