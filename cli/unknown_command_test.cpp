// Mistyped subcommands: edit distance and the suggestion.
#include "cli/unknown_command.h"

#include <catch2/catch.hpp>

using namespace btf::cli;

TEST_CASE("Edit distance counts insertions, deletions and substitutions") {
    CHECK(edit_distance("", "") == 0);
    CHECK(edit_distance("fit", "fit") == 0);
    CHECK(edit_distance("fitt", "fit") == 1);
    CHECK(edit_distance("rendr", "render") == 1);
    CHECK(edit_distance("stauts", "status") == 2);
    CHECK(edit_distance("kitten", "sitting") == 3);
    CHECK(edit_distance("", "plan") == 4);
}

TEST_CASE("The nearest name is suggested only when it is near") {
    const std::vector<std::string> names = {"plan", "render", "fit", "synth", "rig"};
    CHECK(nearest_name("fitt", names) == "fit");
    CHECK(nearest_name("rendre", names) == "render");
    CHECK(nearest_name("sinth", names) == "synth");
    CHECK_FALSE(nearest_name("xxxxxxxxxx", names));
}

TEST_CASE("Unknown commands are found at every level of the tree") {
    CLI::App app{"test"};
    app.name("btf");
    app.add_flag("-q");
    app.add_subcommand("fit");
    CLI::App* rig = app.add_subcommand("rig");
    rig->add_subcommand("status");
    rig->add_subcommand("home");
    const auto message = [&](std::vector<const char*> args) {
        args.insert(args.begin(), "btf");
        return unknown_command_message(app, int(args.size()), args.data());
    };
    CHECK(message({"fitt"}) == "btf: unknown command 'fitt'; did you mean 'fit'?");
    CHECK(message({"-q", "fitt", "--dataset"}) ==
          "btf: unknown command 'fitt'; did you mean 'fit'?");
    CHECK(message({"rig", "stauts"}) ==
          "btf rig: unknown command 'stauts'; did you mean 'status'?");
    CHECK(message({"zzzzzzzz"}) ==
          "btf: unknown command 'zzzzzzzz'; run 'btf --help' for the commands");
    CHECK_FALSE(message({"fit", "anything"}));
    CHECK_FALSE(message({"rig", "home", "x"}));
    CHECK_FALSE(message({"--help"}));
}
