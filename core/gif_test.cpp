#include "core/gif.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"

using namespace btf;
namespace fs = std::filesystem;

TEST_CASE("animated GIF: every frame is a subimage, bad input names the file") {
    const fs::path dir = fs::temp_directory_path() / "btf_core_test_gif";
    fs::remove_all(dir);
    fs::create_directories(dir);
    std::vector<std::vector<uint8_t>> frames;
    for (int i = 0; i < 3; ++i) frames.emplace_back(size_t(8 * 6 * 3), uint8_t(40 + 80 * i));
    write_animated_gif(dir / "a.gif", 8, 6, frames, 12);
    CHECK(count_frames(dir / "a.gif") == 3);
    int files = 0;  // no temporary file is left behind
    for (const auto& e : fs::directory_iterator(dir)) files += e.is_regular_file();
    CHECK(files == 1);

    CHECK_THROWS_WITH(write_animated_gif(dir / "none.gif", 8, 6, {}, 12),
                      Catch::Contains("none.gif") && Catch::Contains("no frames"));
    frames[1].pop_back();
    CHECK_THROWS_WITH(write_animated_gif(dir / "short.gif", 8, 6, frames, 12),
                      Catch::Contains("frame 1 has the wrong size"));
    CHECK_FALSE(fs::exists(dir / "short.gif"));
    CHECK_THROWS_AS(count_frames(dir / "missing.gif"), InputError);
    fs::remove_all(dir);
}
