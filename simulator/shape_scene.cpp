#include "simulator/shape_scene.h"

#include <fmt/format.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"
#include "simulator/embree_rays.h"

namespace btf {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
constexpr double kTwoPi = 2 * std::numbers::pi;

TangentFrame frame_of(const Vector3f& t, const Vector3f& b) {
    return {t, b, t.cross(b)};
}

/// The constant frame of a flat face.
TangentFrame flat_frame(Face face) {
    const Vector3f x(1, 0, 0), y(0, 1, 0), z(0, 0, 1);
    switch (face) {
        case Face::Plane:
        case Face::CapTop:
        case Face::PosZ:
            return frame_of(x, y);
        case Face::CapBottom:
        case Face::NegZ:
            return frame_of(x, -y);
        case Face::PosX:
            return frame_of(y, z);
        case Face::NegX:
            return frame_of(-y, z);
        case Face::PosY:
            return frame_of(-x, z);
        case Face::NegY:
            return frame_of(x, z);
        case Face::Side:
            break;
    }
    return frame_of(x, y);
}

}  // namespace

ShapeKind parse_shape_kind(const std::string& name, const std::string& option) {
    if (name == "plane") return ShapeKind::Plane;
    if (name == "cylinder") return ShapeKind::Cylinder;
    if (name == "box") return ShapeKind::Box;
    throw InputError(option, fmt::format("'{}' is not plane, cylinder or box", name));
}

const char* shape_kind_name(ShapeKind kind) {
    switch (kind) {
        case ShapeKind::Plane:
            return "plane";
        case ShapeKind::Cylinder:
            return "cylinder";
        case ShapeKind::Box:
            return "box";
    }
    return "?";
}

void validate(const Shape& s) {
    auto positive = [](double v, const char* what) {
        if (!(std::isfinite(v) && v > 0))
            throw InputError(what, fmt::format("{} is not a positive length", v));
    };
    positive(s.size, "shape size");
    positive(s.radius, "shape radius");
    if (!(std::isfinite(s.tiles_per_unit) && s.tiles_per_unit > 0 && s.tiles_per_unit < 1e6))
        throw InputError("tiles per unit",
                         fmt::format("{} must be a positive number below 1e6", s.tiles_per_unit));
    if (s.segments < 3 || s.segments > 1 << 20)
        throw InputError("cylinder segments", fmt::format("{} must lie in [3, 2^20]", s.segments));
}

Vector3f half_extent(const Shape& s) {
    const float h = float(0.5 * s.size), r = float(s.radius);
    switch (s.kind) {
        case ShapeKind::Plane:
            return {h, h, 0};
        case ShapeKind::Cylinder:
            return {r, r, h};
        case ShapeKind::Box:
            return {h, h, h};
    }
    return {h, h, h};
}

int cylinder_tiles_around(const Shape& s) {
    return std::max(1, int(std::lround(kTwoPi * s.radius * s.tiles_per_unit)));
}

SurfacePoint surface_point(const Shape& s, Face face, const Vector3f& p) {
    const float k = float(s.tiles_per_unit);
    SurfacePoint out;
    if (face == Face::Side) {
        double phi = std::atan2(double(p.y()), double(p.x()));
        if (phi < 0) phi += kTwoPi;
        const float c = float(std::cos(phi)), sn = float(std::sin(phi));
        out.frame = frame_of(Vector3f(-sn, c, 0), Vector3f(0, 0, 1));
        out.uv = Vector2f(float(phi / kTwoPi * cylinder_tiles_around(s)),
                          (p.z() + float(0.5 * s.size)) * k);
        return out;
    }
    // Flat faces: u and v measured along the frame's axes from the face's corner.
    out.frame = flat_frame(face);
    const float half = float(s.kind == ShapeKind::Cylinder ? s.radius : 0.5 * s.size);
    out.uv =
        Vector2f((out.frame.tangent.dot(p) + half) * k, (out.frame.bitangent.dot(p) + half) * k);
    return out;
}

namespace {
/// The camera's basis and image-plane scale, computed once per frame.
struct RayGenerator {
    Vector3f f, r, u;
    double sx, sy;
    explicit RayGenerator(const PinholeCamera& c) {
        f = (c.target - c.eye).normalized();
        r = f.cross(c.up).normalized();
        u = r.cross(f);
        const double h = std::tan(0.5 * c.vfov_deg * std::numbers::pi / 180);
        sy = 2 * h / c.height;
        sx = 2 * h * double(c.width) / double(c.height) / c.width;
        cx = 0.5 * c.width;
        cy = 0.5 * c.height;
    }
    Vector3f direction(double px, double py) const {
        const float x = float((px - cx) * sx), y = float((cy - py) * sy);
        return (f + x * r + y * u).normalized();
    }
    double cx, cy;
};
}  // namespace

Vector3f PinholeCamera::ray_direction(double px, double py) const {
    return RayGenerator(*this).direction(px, py);
}

void validate(const PinholeCamera& c) {
    if (c.width < 1 || c.height < 1 || c.width > 16384 || c.height > 16384)
        throw InputError("camera", fmt::format("image size {}x{} must lie in 1x1 .. 16384x16384",
                                               c.width, c.height));
    if (!(c.vfov_deg > 0 && c.vfov_deg < 179))
        throw InputError("camera",
                         fmt::format("field of view {} degrees must lie in (0, 179)", c.vfov_deg));
    const Vector3f f = c.target - c.eye;
    if (!(f.norm() > 0) || !(f.normalized().cross(c.up).norm() > 1e-6))
        throw InputError("camera", "the eye, target and up vector do not define a view");
}

ShapeScene::ShapeScene(const Shape& shape) : shape_(shape) {
    validate(shape_);
    build_mesh();
    scene_ = rtcNewScene(device_.get());
    // Watertight traversal: without it rays through a shared edge (a quad's diagonal, the
    // seam between two facets) can slip through and leave holes in the frame.
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geom = rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_QUAD);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(),
                               0, 3 * sizeof(float), (vertices_.size() - 1) / 3);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, quads_.data(), 0,
                               4 * sizeof(uint32_t), quads_.size() / 4);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    device_.check(fmt::format("building the {} scene", shape_kind_name(shape_.kind)));
}

ShapeScene::~ShapeScene() {
    if (scene_) rtcReleaseScene(scene_);
}

void ShapeScene::build_mesh() {
    auto vertex = [&](float x, float y, float z) {
        vertices_.insert(vertices_.end(), {x, y, z});
        return uint32_t(vertices_.size() / 3 - 1);
    };
    auto quad = [&](uint32_t a, uint32_t b, uint32_t c, uint32_t d, Face f) {
        quads_.insert(quads_.end(), {a, b, c, d});
        face_of_quad_.push_back(f);
    };
    // A flat square face of half-size a at distance a along its normal, from its frame.
    auto square = [&](Face f, float a, float offset) {
        const TangentFrame fr = flat_frame(f);
        const Vector3f c = fr.normal * offset;
        uint32_t idx[4];
        const float su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
        for (int i = 0; i < 4; ++i) {
            const Vector3f p = c + fr.tangent * (su[i] * a) + fr.bitangent * (sv[i] * a);
            idx[i] = vertex(p.x(), p.y(), p.z());
        }
        quad(idx[0], idx[1], idx[2], idx[3], f);
    };
    const float half = float(0.5 * shape_.size);
    switch (shape_.kind) {
        case ShapeKind::Plane:
            square(Face::Plane, half, 0);
            break;
        case ShapeKind::Box:
            for (Face f : {Face::PosX, Face::NegX, Face::PosY, Face::NegY, Face::PosZ, Face::NegZ})
                square(f, half, half);
            break;
        case ShapeKind::Cylinder: {
            const int n = shape_.segments;
            const float r = float(shape_.radius);
            std::vector<uint32_t> bottom(static_cast<size_t>(n)), top(static_cast<size_t>(n));
            for (int i = 0; i < n; ++i) {
                const double phi = kTwoPi * i / n;
                const float x = r * float(std::cos(phi)), y = r * float(std::sin(phi));
                bottom[size_t(i)] = vertex(x, y, -half);
                top[size_t(i)] = vertex(x, y, half);
            }
            for (int i = 0; i < n; ++i) {
                const size_t j = size_t((i + 1) % n);
                quad(bottom[size_t(i)], bottom[j], top[j], top[size_t(i)], Face::Side);
            }
            if (shape_.capped) {
                // Fan triangles, stored as quads whose last two vertices coincide.
                const uint32_t cb = vertex(0, 0, -half), ct = vertex(0, 0, half);
                for (int i = 0; i < n; ++i) {
                    const size_t j = size_t((i + 1) % n);
                    quad(ct, top[size_t(i)], top[j], top[j], Face::CapTop);
                    quad(cb, bottom[j], bottom[size_t(i)], bottom[size_t(i)], Face::CapBottom);
                }
            }
            break;
        }
    }
    vertices_.push_back(0.0f);  // Embree reads vertices with 16-byte loads
}

double ShapeScene::bounding_radius() const {
    const double h = 0.5 * shape_.size;
    switch (shape_.kind) {
        case ShapeKind::Plane:
            return h * std::sqrt(2.0);
        case ShapeKind::Box:
            return h * std::sqrt(3.0);
        case ShapeKind::Cylinder:
            return std::hypot(shape_.radius, h);
    }
    return h;
}

std::optional<ShapeHit> ShapeScene::intersect(const Vector3f& origin, const Vector3f& d) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRayHit rh;
    init_ray(rh.ray, origin, d, kInf);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene_, &context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    ShapeHit h;
    h.distance = rh.ray.tfar;
    h.position = origin + d * rh.ray.tfar;
    h.face = face_of_quad_[rh.hit.primID];
    h.point = surface_point(shape_, h.face, h.position);
    return h;
}

bool ShapeScene::occluded(const Vector3f& origin, const Vector3f& d, float tfar) const {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    RTCRay ray;
    init_ray(ray, origin, d, tfar);
    rtcOccluded1(scene_, &context, &ray);
    return ray.tfar < 0;  // Embree marks an occluded ray with tfar = -inf
}

TracedPixel ShapeScene::shade_inputs(const ShapeHit& hit, const Vector3f& eye,
                                     const SceneLight& light, const TraceOptions& options) const {
    TracedPixel px;
    px.hit = true;
    px.face = hit.face;
    px.u = hit.point.uv.x();
    px.v = hit.point.uv.y();
    TangentFrame frame = hit.point.frame;
    const Vector3f to_eye = (eye - hit.position).normalized();
    // The inside of an open tube is the same sheet seen from its back: shade it in the
    // inward frame (normal and bitangent flipped keeps the frame right-handed).
    if (hit.face == Face::Side && !shape_.capped && frame.normal.dot(to_eye) < 0) {
        frame.normal = -frame.normal;
        frame.bitangent = -frame.bitangent;
    }
    Vector3f to_light = light.direction;
    float distance = kInf;
    px.irradiance = light.intensity;
    if (!light.directional) {
        const Vector3f l = light.position - hit.position;
        distance = l.norm();
        to_light = l / distance;
        px.irradiance = light.intensity / (distance * distance);
    }
    px.view = frame.to_local(to_eye);
    px.light = frame.to_local(to_light);
    if (options.shadows && px.light.z() > 0 && px.view.z() > 0) {
        const float eps = 1e-4f * float(std::max(shape_.size, shape_.radius));
        if (occluded(hit.position + frame.normal * eps, to_light, distance)) px.irradiance = 0;
    }
    return px;
}

void ShapeScene::trace_rows(const PinholeCamera& camera, const SceneLight& light, int y0, int y1,
                            TracedPixel* out, const TraceOptions& options) const {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
    const int w = camera.width;
    const RayGenerator rays(camera);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    for (int y = y0; y < y1; ++y) {
        TracedPixel* row = out + size_t(y - y0) * size_t(w);
        for (int x0 = 0; x0 < w; x0 += 8) {
            const int count = std::min(8, w - x0);
            Vector3f dirs[8];
            for (int k = 0; k < count; ++k) dirs[k] = rays.direction(x0 + k + 0.5, y + 0.5);
            if (!options.packets) {
                for (int k = 0; k < count; ++k) {
                    const auto hit = intersect(camera.eye, dirs[k]);
                    row[x0 + k] =
                        hit ? shade_inputs(*hit, camera.eye, light, options) : TracedPixel{};
                }
                continue;
            }
            alignas(32) int valid[8];
            alignas(32) RTCRayHit8 rh;
            for (int k = 0; k < 8; ++k) {
                const bool used = k < count;
                valid[k] = used ? -1 : 0;
                const Vector3f& d = used ? dirs[k] : dirs[0];
                set_lane(rh.ray, k, camera.eye, d, kInf);
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect8(valid, scene_, &context, &rh);
            for (int k = 0; k < count; ++k) {
                if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) {
                    row[x0 + k] = TracedPixel{};
                    continue;
                }
                ShapeHit h;
                h.distance = rh.ray.tfar[k];
                h.position = camera.eye + dirs[k] * h.distance;
                h.face = face_of_quad_[rh.hit.primID[k]];
                h.point = surface_point(shape_, h.face, h.position);
                row[x0 + k] = shade_inputs(h, camera.eye, light, options);
            }
        }
    }
}

}  // namespace btf
