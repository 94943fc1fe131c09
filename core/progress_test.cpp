// ProgressBar off a terminal: one line per tenth in one format, the final line once.
#include "core/progress.h"

#include <unistd.h>
#include <catch2/catch.hpp>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <vector>

using namespace btf;

namespace {

/// What `f` writes on stderr (a file, so not a terminal).
template <class F>
std::vector<std::string> stderr_lines(F&& f) {
    std::fflush(stderr);
    char path[] = "/tmp/btf_progress_testXXXXXX";
    const int fd = ::mkstemp(path);
    const int saved = ::dup(2);
    ::dup2(fd, 2);
    f();
    std::fflush(stderr);
    ::dup2(saved, 2);
    ::close(saved);
    ::close(fd);
    std::ifstream in(path);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    std::remove(path);
    return lines;
}

}  // namespace

TEST_CASE("ProgressBar prints a line per tenth and the final line once") {
    const auto lines = stderr_lines([] {
        ProgressBar bar("render", 20);
        for (int i = 0; i < 20; ++i) bar.advance();
        bar.finish();
        bar.finish();
    });
    REQUIRE(lines.size() == 11);  // the first item, each further tenth, the final line
    const std::regex shape(
        "render [0-9]+/20 \\[[#.]{30}\\] +[0-9]+%  [0-9.]+/s  elapsed [0-9.]+s.*");
    for (const auto& line : lines) CHECK(std::regex_match(line, shape));
    CHECK(lines.back().rfind("render 20/20 [##############################] 100%", 0) == 0);
    CHECK(lines.back().find("eta") == std::string::npos);
}

TEST_CASE("A weighted ProgressBar shows the ETA from estimates and a note") {
    const auto lines = stderr_lines([] {
        ProgressBar bar("capture", 4, 8.0, false);
        bar.advance(2.0, "v000 l001");
        bar.advance(2.0, "v000 l002");
        bar.abandon();
        bar.finish();  // nothing after abandon
    });
    REQUIRE(lines.size() == 2);
    CHECK(lines[0].rfind("capture 1/4 [#######.......................]  25%", 0) == 0);
    CHECK_THAT(lines[0], Catch::Contains("eta ") && Catch::EndsWith("  v000 l001"));
    CHECK_THAT(lines[1], Catch::EndsWith("v000 l002"));
}

TEST_CASE("A quiet ProgressBar prints nothing") {
    CHECK(stderr_lines([] {
              ProgressBar bar("x", 3, true);
              bar.advance(3);
          }).empty());
}

TEST_CASE("progress_duration") {
    CHECK(progress_duration(0) == "0.0s");
    CHECK(progress_duration(37.46) == "37.5s");
    CHECK(progress_duration(205) == "3m25s");
    CHECK(progress_duration(7500) == "2h05m");
}
