// A mistyped subcommand (`btf fitt`, `btf rig stauts`) is named, with the nearest known one.
#pragma once

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace btf::cli {

/// Levenshtein distance: insertions, deletions and substitutions, each costing one.
size_t edit_distance(std::string_view a, std::string_view b);

/// The candidate nearest to `word`, if any is near enough to be a likely typo.
std::optional<std::string> nearest_name(std::string_view word,
                                        const std::vector<std::string>& candidates);

/// Walks argv down the command tree of `app` (whose commands take only flags before their
/// subcommand) and, at the first word that is not a subcommand where one is expected,
/// returns "btf: unknown command 'fitt'; did you mean 'fit'?".
std::optional<std::string> unknown_command_message(const CLI::App& app, int argc,
                                                   const char* const* argv);

}  // namespace btf::cli
