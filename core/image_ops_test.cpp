#include "core/image_ops.h"

#include <catch2/catch.hpp>

#include <filesystem>

#include "core/error.h"

using namespace btf;

TEST_CASE("image ops: RGB channels, box resize, RMSE") {
    Image grey(2, 1, 1);
    grey.at(1, 0, 0) = 0.5f;
    const Image rgb = rgb_channels(grey);
    REQUIRE(rgb.channels() == 3);
    CHECK(rgb.at(1, 0, 2) == 0.5f);
    Image four(1, 1, 4);
    four.at(0, 0, 3) = 9;
    CHECK(rgb_channels(four).values() == std::vector<float>{0, 0, 0});

    Image img(4, 2, 1);
    for (int x = 0; x < 4; ++x) img.at(x, 0, 0) = img.at(x, 1, 0) = float(x);
    const Image half = box_resize(img, 2, 1);
    CHECK(half.at(0, 0, 0) == Approx(0.5));
    CHECK(half.at(1, 0, 0) == Approx(2.5));
    const Image up = box_resize(img, 8, 4);  // upsizing repeats texels
    CHECK(up.at(7, 3, 0) == 3);

    Image a(2, 2, 1, 1.0f), b(2, 2, 1, 1.0f);
    CHECK(image_rmse(a, b) == 0);
    b.at(0, 0, 0) = 3;  // one difference of 2 over four values
    CHECK(image_rmse(a, b) == Approx(1.0));
    CHECK_THROWS_AS(image_rmse(a, Image(2, 2, 3)), Error);
}

TEST_CASE("image ops: the error heat map runs black, red, yellow, white") {
    Image truth(4, 1, 3), other(4, 1, 3);
    const float errors[4] = {0, 1.0f / 3, 2.0f / 3, 5};
    for (int x = 0; x < 4; ++x)
        for (int c = 0; c < 3; ++c) other.at(x, 0, c) = errors[x];
    const auto px = error_heatmap(other, truth, 1.0);
    CHECK(std::vector<uint8_t>(px.begin(), px.begin() + 3) == std::vector<uint8_t>{0, 0, 0});
    CHECK(std::vector<uint8_t>(px.begin() + 3, px.begin() + 6) == std::vector<uint8_t>{255, 0, 0});
    CHECK(std::vector<uint8_t>(px.begin() + 6, px.begin() + 9) ==
          std::vector<uint8_t>{255, 255, 0});
    CHECK(std::vector<uint8_t>(px.begin() + 9, px.end()) == std::vector<uint8_t>{255, 255, 255});
}

TEST_CASE("image ops: a tile sheet places tiles in a grid on white") {
    TileSheet sheet(2, 1, 3, 2, 1);
    CHECK(sheet.width() == 2 * (3 + 1) + 1);
    CHECK(sheet.height() == 2 + 2);
    sheet.draw(0, 0, Image(6, 4, 1, 1.0f));  // grey, resized and repeated to RGB
    sheet.fill(1, 0, 64);
    auto at = [&](int x, int y, int c) { return int(sheet.pixels()[(size_t(y) * 9 + x) * 3 + c]); };
    CHECK(at(0, 0, 0) == 255);  // the gap
    CHECK(at(1, 1, 0) == 255);  // tile 0: linear 1 is white
    CHECK(at(5, 1, 1) == 64);   // tile 1
    CHECK(at(4, 1, 2) == 255);  // the gap between them
    CHECK_THROWS_AS(sheet.fill(2, 0, 0), Error);
    const auto path = std::filesystem::temp_directory_path() / "btf_core_test_sheet.png";
    sheet.write_png(path);
    CHECK(read_image(path).width() == 9);
    std::filesystem::remove(path);
}
