// ShapeScene: tangent frames and texture coordinates of each shape, local directions at known
// points, tiling, traced frames (packets vs single rays), the open cylinder's inside and its
// shadows, and bad input.
#include "simulator/shape_scene.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <numbers>

#include "core/error.h"

using namespace btf;
using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

Shape make(ShapeKind kind, bool capped = true) {
    Shape s;
    s.kind = kind;
    s.capped = capped;
    s.tiles_per_unit = 1.5;
    return s;
}

void check_near(const Vector3f& a, const Vector3f& b, double eps = 1e-5) {
    INFO("(" << a.transpose() << ") vs (" << b.transpose() << ")");
    CHECK((a - b).norm() < eps);
}

/// Points on each face of a shape, with the face's outward normal there.
struct FacePoint {
    Face face;
    Vector3f p, normal;
};

std::vector<FacePoint> sample_points(const Shape& s) {
    const float a = float(0.5 * s.size), r = float(s.radius);
    std::vector<FacePoint> out;
    switch (s.kind) {
        case ShapeKind::Plane:
            out.push_back({Face::Plane, {0.3f, -0.7f, 0}, {0, 0, 1}});
            break;
        case ShapeKind::Box:
            out.push_back({Face::PosX, {a, 0.2f, -0.4f}, {1, 0, 0}});
            out.push_back({Face::NegX, {-a, 0.2f, -0.4f}, {-1, 0, 0}});
            out.push_back({Face::PosY, {0.1f, a, 0.3f}, {0, 1, 0}});
            out.push_back({Face::NegY, {0.1f, -a, 0.3f}, {0, -1, 0}});
            out.push_back({Face::PosZ, {-0.2f, 0.6f, a}, {0, 0, 1}});
            out.push_back({Face::NegZ, {-0.2f, 0.6f, -a}, {0, 0, -1}});
            break;
        case ShapeKind::Cylinder:
            for (double phi : {0.1, 1.3, 2.9, 4.4, 6.1}) {
                const Vector3f n(float(std::cos(phi)), float(std::sin(phi)), 0);
                out.push_back({Face::Side, r * n + Vector3f(0, 0, 0.37f), n});
            }
            out.push_back({Face::CapTop, {0.1f, -0.2f, a}, {0, 0, 1}});
            out.push_back({Face::CapBottom, {0.1f, -0.2f, -a}, {0, 0, -1}});
            break;
    }
    return out;
}

}  // namespace

TEST_CASE("surface_point: frames are orthonormal, right-handed, outward, tangent along dP/du") {
    for (ShapeKind kind : {ShapeKind::Plane, ShapeKind::Cylinder, ShapeKind::Box}) {
        const Shape s = make(kind);
        for (const FacePoint& fp : sample_points(s)) {
            INFO(shape_kind_name(kind) << " face " << int(fp.face));
            const SurfacePoint sp = surface_point(s, fp.face, fp.p);
            const TangentFrame& f = sp.frame;
            CHECK(f.tangent.norm() == Approx(1).epsilon(1e-6));
            CHECK(f.bitangent.norm() == Approx(1).epsilon(1e-6));
            CHECK(std::abs(f.tangent.dot(f.bitangent)) < 1e-6);
            check_near(f.tangent.cross(f.bitangent), f.normal);
            check_near(f.normal, fp.normal);
            // Moving a little along the tangent (on the surface) advances u at tiles_per_unit
            // per unit length and leaves v; along the bitangent the other way round.
            const float h = 1e-3f;
            auto on_surface = [&](Vector3f q) {
                if (fp.face == Face::Side) {
                    q.head<2>() *= float(s.radius) / q.head<2>().norm();
                }
                return q;
            };
            const SurfacePoint du = surface_point(s, fp.face, on_surface(fp.p + h * f.tangent));
            const SurfacePoint dv = surface_point(s, fp.face, on_surface(fp.p + h * f.bitangent));
            const double rate_u = fp.face == Face::Side
                                      ? cylinder_tiles_around(s) / (2 * std::numbers::pi * s.radius)
                                      : s.tiles_per_unit;
            CHECK((du.uv.x() - sp.uv.x()) / h == Approx(rate_u).epsilon(2e-3));
            CHECK(std::abs(du.uv.y() - sp.uv.y()) < 1e-5);
            CHECK((dv.uv.y() - sp.uv.y()) / h == Approx(s.tiles_per_unit).epsilon(2e-3));
            CHECK(std::abs(dv.uv.x() - sp.uv.x()) < 1e-5);
        }
    }
}

TEST_CASE("surface_point: local directions of known world directions at known points") {
    // Cylinder at azimuth 90°: tangent -x, bitangent +z, normal +y.
    const Shape cyl = make(ShapeKind::Cylinder);
    const TangentFrame f = surface_point(cyl, Face::Side, {0, 0.5f, 0}).frame;
    check_near(f.to_local({0, 1, 0}), {0, 0, 1});
    check_near(f.to_local({-1, 0, 0}), {1, 0, 0});
    check_near(f.to_local({0, 0, 1}), {0, 1, 0});
    const Vector3f w = Vector3f(-1, 1, 0).normalized();  // 45° from the normal towards u
    check_near(f.to_local(w), Vector3f(1, 0, 1).normalized());
    // Box -x face: tangent -y, bitangent +z.
    const TangentFrame b = surface_point(make(ShapeKind::Box), Face::NegX, {-1, 0, 0}).frame;
    check_near(b.to_local({-1, 0, 0}), {0, 0, 1});
    check_near(b.to_local({0, -1, 0}), {1, 0, 0});
    // Plane: the world frame is the texture frame.
    const TangentFrame p = surface_point(make(ShapeKind::Plane), Face::Plane, {0, 0, 0}).frame;
    check_near(p.to_local(Vector3f(0.3f, -0.4f, 0.866f)), Vector3f(0.3f, -0.4f, 0.866f));
}

TEST_CASE("surface_point: tiling — corners, the cylinder's seam and whole tiles around") {
    Shape s = make(ShapeKind::Plane);
    s.size = 2;
    s.tiles_per_unit = 1.5;
    const Vector2f lo = surface_point(s, Face::Plane, {-1, -1, 0}).uv;
    const Vector2f hi = surface_point(s, Face::Plane, {1, 1, 0}).uv;
    CHECK(lo.x() == Approx(0).margin(1e-6));
    CHECK(lo.y() == Approx(0).margin(1e-6));
    CHECK(hi.x() == Approx(3));
    CHECK(hi.y() == Approx(3));
    Shape c = make(ShapeKind::Cylinder);
    c.radius = 0.5;
    c.tiles_per_unit = 1.0;  // circumference π → 3 whole tiles
    CHECK(cylinder_tiles_around(c) == 3);
    const float just_before = surface_point(c, Face::Side, {0.5f, -1e-6f, 0}).uv.x();
    const float just_after = surface_point(c, Face::Side, {0.5f, 1e-6f, 0}).uv.x();
    CHECK(just_before == Approx(3).epsilon(1e-5));  // the seam: u = 3 ≡ 0 in tiles
    CHECK(just_after == Approx(0).margin(1e-5));
    c.tiles_per_unit = 0.01;
    CHECK(cylinder_tiles_around(c) == 1);
}

TEST_CASE("ShapeScene: rays hit the faces where the geometry is, with exact frames") {
    SECTION("plane head-on") {
        ShapeScene scene(make(ShapeKind::Plane));
        auto hit = scene.intersect({0.25f, 0.5f, 3}, {0, 0, -1});
        REQUIRE(hit);
        CHECK(hit->distance == Approx(3));
        CHECK(hit->point.uv.x() == Approx(1.875f));  // (0.25 + 1) · 1.5
        CHECK(hit->point.uv.y() == Approx(2.25f));
        CHECK(!scene.intersect({1.1f, 0, 3}, {0, 0, -1}));  // beyond the edge
    }
    SECTION("box faces") {
        ShapeScene scene(make(ShapeKind::Box));
        auto hit = scene.intersect({5, 0.1f, 0.2f}, {-1, 0, 0});
        REQUIRE(hit);
        CHECK(hit->face == Face::PosX);
        CHECK(hit->position.x() == Approx(1));
        hit = scene.intersect({0.1f, 0.2f, -5}, {0, 0, 1});
        REQUIRE(hit);
        CHECK(hit->face == Face::NegZ);
        check_near(hit->point.frame.normal, {0, 0, -1});
    }
    SECTION("cylinder side and caps; the facets stay within the exact surface") {
        ShapeScene scene(make(ShapeKind::Cylinder));
        for (double phi : {0.0, 0.7, 2.0, 3.3, 5.9}) {
            const Vector3f n(float(std::cos(phi)), float(std::sin(phi)), 0);
            auto hit = scene.intersect(n * 3 + Vector3f(0, 0, 0.2f), -n);
            REQUIRE(hit);
            CHECK(hit->face == Face::Side);
            CHECK(hit->position.head<2>().norm() == Approx(0.5).epsilon(1e-4));
            check_near(hit->point.frame.normal, n, 1e-5);
        }
        auto top = scene.intersect({0.1f, 0.1f, 4}, {0, 0, -1});
        REQUIRE(top);
        CHECK(top->face == Face::CapTop);
        CHECK(top->position.z() == Approx(1));
        ShapeScene open(make(ShapeKind::Cylinder, false));
        auto inside = open.intersect({0.1f, 0.1f, 4}, {0, 0, -1});
        CHECK(!inside);  // straight down the open tube
    }
}

TEST_CASE("ShapeScene: traced frames — view and light in the tangent frame, packets = singles") {
    const ShapeScene scene(make(ShapeKind::Box));
    PinholeCamera cam;
    cam.eye = {3, -2.5f, 2};
    cam.width = 37;  // not a multiple of the packet width
    cam.height = 23;
    SceneLight light;
    light.directional = false;
    light.position = {2, 1, 3};
    light.intensity = 4;
    std::vector<TracedPixel> a(size_t(cam.width * cam.height)), b(a.size());
    scene.trace_rows(cam, light, 0, cam.height, a.data(), {false, true});
    scene.trace_rows(cam, light, 0, cam.height, b.data(), {false, false});
    int hits = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        REQUIRE(a[i].hit == b[i].hit);
        if (!a[i].hit) continue;
        ++hits;
        CHECK(a[i].u == Approx(b[i].u).margin(1e-5));
        CHECK(a[i].v == Approx(b[i].v).margin(1e-5));
        check_near(a[i].view, b[i].view, 1e-5);
        CHECK(a[i].view.norm() == Approx(1).epsilon(1e-5));
        CHECK(a[i].view.z() > 0);  // a convex body shows only faces turned to the camera
    }
    CHECK(hits > int(a.size()) / 4);
    // The centre pixel looks at the origin: the hit's local view is the world ray reversed,
    // and the point light's local direction and 1/d² follow from where it hit.
    const int cx = cam.width / 2, cy = cam.height / 2;
    const TracedPixel& c = a[size_t(cy * cam.width + cx)];
    REQUIRE(c.hit);
    const Vector3f d = cam.ray_direction(cx + 0.5, cy + 0.5);
    auto hit = scene.intersect(cam.eye, d);
    REQUIRE(hit);
    const TangentFrame& f = hit->point.frame;
    check_near(c.view, f.to_local(-d), 1e-5);
    const Vector3f l = light.position - hit->position;
    check_near(c.light, f.to_local(l.normalized()), 1e-5);
    CHECK(c.irradiance == Approx(4 / l.squaredNorm()).epsilon(1e-5));
}

TEST_CASE("ShapeScene: the inside of an open cylinder is shaded in the inward frame and shadowed") {
    const ShapeScene scene(make(ShapeKind::Cylinder, false));
    // Looking down into the tube at the far wall (at -y) from above.
    const Vector3f eye(0, 0.3f, 3);
    const Vector3f target(0, -0.5f, -0.3f);
    auto hit = scene.intersect(eye, (target - eye).normalized());
    REQUIRE(hit);
    CHECK(hit->face == Face::Side);
    SceneLight light;
    light.direction = Vector3f(0, -1, 1).normalized();  // from beyond the far wall: its back
    TracedPixel px = scene.shade_inputs(*hit, eye, light, {true, true});
    CHECK(px.view.z() > 0);   // the inner face turned to the camera
    CHECK(px.light.z() < 0);  // the light is behind the inner face: black by the horizon
    light.direction = Vector3f(0, 1, 1).normalized();  // over the near wall onto the far one
    px = scene.shade_inputs(*hit, eye, light, {true, true});
    CHECK(px.light.z() > 0);
    // Light coming in at 45° over the near wall reaches the far wall only above
    // z = 1 − 1 = 0 (the tube is 1 wide, 2 tall); the hit below that is in the wall's shadow.
    CHECK(hit->position.z() < 0);
    CHECK(px.irradiance == 0);
    const TracedPixel lit = scene.shade_inputs(*hit, eye, light, {false, true});
    CHECK(lit.irradiance == 1);
}

TEST_CASE("ShapeScene: bad input names the option") {
    CHECK_THROWS_WITH(parse_shape_kind("sphere", "--shape"),
                      "--shape: 'sphere' is not plane, cylinder or box");
    Shape s;
    s.size = -1;
    CHECK_THROWS_AS(ShapeScene(s), InputError);
    PinholeCamera c;
    c.width = 0;
    CHECK_THROWS_WITH(validate(c), Catch::Contains("camera: image size"));
    c.width = 10;
    c.vfov_deg = 180;
    CHECK_THROWS_WITH(validate(c), Catch::Contains("camera: field of view"));
}
