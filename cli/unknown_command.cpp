#include "cli/unknown_command.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

namespace btf::cli {

size_t edit_distance(std::string_view a, std::string_view b) {
    // One row of the dynamic-programming table at a time.
    std::vector<size_t> row(b.size() + 1);
    std::iota(row.begin(), row.end(), size_t(0));
    for (size_t i = 1; i <= a.size(); ++i) {
        size_t diagonal = row[0];
        row[0] = i;
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t above = row[j];
            row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
            diagonal = above;
        }
    }
    return row[b.size()];
}

std::optional<std::string> nearest_name(std::string_view word,
                                        const std::vector<std::string>& candidates) {
    std::optional<std::string> best;
    size_t best_distance = 0;
    for (const std::string& c : candidates) {
        const size_t d = edit_distance(word, c);
        if (!best || d < best_distance) best = c, best_distance = d;
    }
    // More than a third of the word changed is no longer a typo.
    if (!best || best_distance > std::max<size_t>(2, word.size() / 3)) return std::nullopt;
    return best;
}

std::optional<std::string> unknown_command_message(const CLI::App& app, int argc,
                                                   const char* const* argv) {
    const CLI::App* level = &app;
    std::string path = app.get_name();
    for (int i = 1; i < argc; ++i) {
        const std::string_view word = argv[i];
        if (word.empty() || word.front() == '-') continue;
        std::vector<std::string> names;
        for (const CLI::App* sub : level->get_subcommands({})) names.push_back(sub->get_name());
        if (names.empty()) return std::nullopt;  // a command's own arguments from here on
        const CLI::App* next = nullptr;
        for (const CLI::App* sub : level->get_subcommands({}))
            if (sub->check_name(std::string(word))) next = sub;
        if (!next) {
            const std::optional<std::string> near = nearest_name(word, names);
            return fmt::format("{}: unknown command '{}'; {}", path, word,
                               near ? fmt::format("did you mean '{}'?", *near)
                                    : fmt::format("run '{} --help' for the commands", path));
        }
        level = next;
        path += " " + next->get_name();
    }
    return std::nullopt;
}

}  // namespace btf::cli
