// HeightfieldScene: grids split beyond Embree's 32767-vertex limit, tile wrapping, and the
// device's error callback.
#include "simulator/scene.h"

#include <catch2/catch.hpp>

#include "core/error.h"
#include "simulator/procedural.h"
#include "simulator/renderer.h"

using namespace btf;
using Eigen::Vector3f;

TEST_CASE("HeightfieldScene: a field wider than 32767 texels is split into grids that all trace") {
    // 40000 x 4 texels of V-grooves: a missing or misplaced grid would let rays through.
    const int w = 40000, h = 4;
    Heightfield field(w, h, 0.5f);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) field.height_at(i, j) = -float(std::min(i % 8, 8 - i % 8));
    HeightfieldScene scene(field);
    for (int i = 0; i < w; i += 97) {
        float x = float(i) + 0.37f;
        auto hit = scene.intersect(Vector3f(x, 1.5f, 5.0f), Vector3f(0, 0, -1));
        REQUIRE(hit);
        float k = std::fmod(x, 8.0f);
        CHECK(hit->position.z() == Approx(-std::min(k, 8 - k)).margin(1e-3));
        CHECK(hit->normal.x() == Approx((k < 4 ? 1 : -1) * std::sqrt(0.5)).margin(1e-4));
    }
    // The whole strip rendered head-on under a light from the normal: every texel lit.
    Surface s;
    s.field = field;
    RenderOptions o;
    o.size = w;
    o.spp = 1;
    Image img = Renderer(s, o).render(Direction(), Direction(), 1);
    REQUIRE(img.height() == 4);
    for (float v : img.values())
        REQUIRE(v == Approx(0.5 / 3.14159265358979 * std::sqrt(0.5)).epsilon(1e-4));
}

TEST_CASE("HeightfieldScene: rays re-enter the tile on the opposite edge") {
    Heightfield field = make_block({16, 4, 3.0, 1, 0});  // top [6, 10]² at height 3
    HeightfieldScene scene(field);
    // Start at x = 2 heading -x, dropping 0.1 per texel: the ray crosses the tile edge and
    // meets the block's right side (z = 3 (11 - x) on x in [10, 11]) in the wrapped tile,
    // where 3 (11 - x) = 3.5 - 0.1 (2 + 16 - x), i.e. x = 31.3 / 3.1.
    Vector3f d = Vector3f(-1, 0, -0.1f).normalized();
    auto hit = scene.intersect(Vector3f(2.0f, 8.0f, 3.5f), d);
    REQUIRE(hit);
    double x = 31.3 / 3.1;
    CHECK(hit->position.x() == Approx(x).margin(1e-4));
    CHECK(hit->position.z() == Approx(3 * (11 - x)).margin(1e-4));
    CHECK(hit->distance == Approx((18 - x) * std::sqrt(1.01)).epsilon(1e-5));
    // Blocked by the neighbouring tile's block, seen across the edge.
    CHECK(scene.occluded(Vector3f(1.0f, 8.0f, 0.0f), Vector3f(-1, 0, 0.2f).normalized()));
    CHECK(!scene.occluded(Vector3f(1.0f, 8.0f, 0.0f), Vector3f(-1, 0, 0.5f).normalized()));
    CHECK(scene.occluded(Vector3f(1.0f, 8.0f, 0.0f), Vector3f(-1, 0, 0)));
}

TEST_CASE("EmbreeDevice: errors reach the one callback and are rethrown with context") {
    EmbreeDevice device;
    CHECK_NOTHROW(device.check("idle"));
    rtcNewGeometry(device.get(), RTCGeometryType(999));
    CHECK_THROWS_WITH(device.check("testing"),
                      Catch::Contains("Embree error") && Catch::Contains("while testing"));
    CHECK_NOTHROW(device.check("after"));
}
