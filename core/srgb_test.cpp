#include "core/srgb.h"

#include <catch2/catch.hpp>

#include <limits>

using namespace btf;

TEST_CASE("sRGB: 8-bit encoding follows the transfer curve, clamped") {
    Image img(4, 1, 1);
    img.at(0, 0, 0) = 0.0f;
    img.at(1, 0, 0) = 0.5f;
    img.at(2, 0, 0) = 2.0f;
    img.at(3, 0, 0) = std::numeric_limits<float>::quiet_NaN();
    auto px = to_srgb8(img);
    CHECK(int(px[0]) == 0);
    CHECK(int(px[1]) == 188);  // 0.5 linear is 0.735 in sRGB
    CHECK(int(px[2]) == 255);
    CHECK(int(px[3]) == 0);
    CHECK(int(to_srgb8(img, 0.25f)[2]) == 188);           // exposure scales before encoding
    CHECK(to_srgb8(Image(2, 2, 4)).size() == 2 * 2 * 3);  // alpha dropped
}

TEST_CASE("sRGB: decoding inverts encoding and leaves alpha") {
    for (float v : {0.0f, 0.002f, 0.01f, 0.2f, 0.5f, 1.0f})
        CHECK(srgb_to_linear(linear_to_srgb(v)) == Approx(v).margin(1e-6));
    CHECK(linear_to_srgb(0.5f) == Approx(0.7354f).epsilon(1e-3));
    Image img(1, 1, 4, 0.5f);
    srgb_decode(img);
    CHECK(img.at(0, 0, 0) == Approx(0.2140f).epsilon(1e-3));
    CHECK(img.at(0, 0, 2) == Approx(0.2140f).epsilon(1e-3));
    CHECK(img.at(0, 0, 3) == 0.5f);
}
