#include "simulator/scene.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "simulator/embree_rays.h"

namespace btf {

using Eigen::Vector3f;

namespace {
constexpr float kInf = std::numeric_limits<float>::infinity();
// Grid primitives hold at most 32767 vertices per side; neighbouring grids share an edge.
constexpr int kMaxGridCells = 32766;
// A ray crossing more tiles than this is treated as escaping (it runs nearly horizontal).
constexpr int kMaxSegments = 4096;

}  // namespace

EmbreeDevice::EmbreeDevice() {
    device_ = rtcNewDevice(nullptr);
    if (!device_)
        throw Error(fmt::format("Embree: cannot create a device (error {})",
                                int(rtcGetDeviceError(nullptr))));
    rtcSetDeviceErrorFunction(device_, &EmbreeDevice::on_error, this);
}

EmbreeDevice::~EmbreeDevice() {
    if (device_) rtcReleaseDevice(device_);
}

void EmbreeDevice::on_error(void* self, RTCError code, const char* message) {
    auto* d = static_cast<EmbreeDevice*>(self);
    std::lock_guard lock(d->mutex_);
    if (d->first_error_.empty())
        d->first_error_ =
            fmt::format("error {}: {}", int(code), message ? message : "(no message)");
}

void EmbreeDevice::check(const std::string& during) const {
    std::lock_guard lock(mutex_);
    if (first_error_.empty()) return;
    std::string message = fmt::format("Embree {} while {}", first_error_, during);
    first_error_.clear();
    throw Error(message);
}

HeightfieldScene::HeightfieldScene(const Heightfield& field)
    : width_(field.width()), height_(field.height()) {
    min_z_ = field.min_height();
    max_z_ = field.max_height();
    float extent = std::max({float(width_), float(height_), std::abs(min_z_), std::abs(max_z_)});
    // Hit points carry float rounding proportional to their coordinates.
    epsilon_ = 1e-4f + 4e-6f * extent;
    slab_margin_ = 0.01f + 1e-4f * extent;

    // The tile's vertices plus one wrapped row and column, so the cells between the last
    // vertex and the first of the next tile exist; padded by one float for 16-byte loads.
    const int vw = width_ + 1, vh = height_ + 1;
    vertices_.assign(size_t(vw) * size_t(vh) * 3 + 1, 0.0f);
    for (int j = 0; j < vh; ++j)
        for (int i = 0; i < vw; ++i) {
            float* v = &vertices_[(size_t(j) * vw + i) * 3];
            v[0] = float(i);
            v[1] = float(j);
            v[2] = field.height_at(i, j);  // wraps for i == width, j == height
        }

    scene_ = rtcNewScene(device_.get());
    RTCGeometry geom = rtcNewGeometry(device_.get(), RTC_GEOMETRY_TYPE_GRID);
    rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(),
                               0, 3 * sizeof(float), size_t(vw) * size_t(vh));
    std::vector<RTCGrid> grids;
    for (int j0 = 0; j0 < height_; j0 += kMaxGridCells)
        for (int i0 = 0; i0 < width_; i0 += kMaxGridCells) {
            RTCGrid g;
            g.startVertexID = unsigned(j0 * vw + i0);
            g.stride = unsigned(vw);
            g.width = (unsigned short)(std::min(kMaxGridCells, width_ - i0) + 1);
            g.height = (unsigned short)(std::min(kMaxGridCells, height_ - j0) + 1);
            grids.push_back(g);
        }
    auto* grid_buffer = static_cast<RTCGrid*>(rtcSetNewGeometryBuffer(
        geom, RTC_BUFFER_TYPE_GRID, 0, RTC_FORMAT_GRID, sizeof(RTCGrid), grids.size()));
    if (grid_buffer) std::copy(grids.begin(), grids.end(), grid_buffer);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(scene_, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(scene_);
    device_.check(fmt::format("building the {} x {} heightfield", width_, height_));
}

HeightfieldScene::~HeightfieldScene() {
    if (scene_) rtcReleaseScene(scene_);
}

Vector3f HeightfieldScene::wrap(Vector3f p) const {
    // Most points (hits, lifted shadow origins) already lie in the tile.
    if (p.x() >= 0 && p.x() <= float(width_) && p.y() >= 0 && p.y() <= float(height_)) return p;
    p.x() -= float(width_) * std::floor(p.x() / float(width_));
    p.y() -= float(height_) * std::floor(p.y() / float(height_));
    // floor() of a tiny negative value can land exactly on the far edge; both edges are valid.
    p.x() = std::clamp(p.x(), 0.0f, float(width_));
    p.y() = std::clamp(p.y(), 0.0f, float(height_));
    return p;
}

Vector3f HeightfieldScene::primary_origin(const Vector3f& base, const Vector3f& to_camera) const {
    float s = (max_z_ + slab_margin_ - base.z()) / to_camera.z();
    return wrap(base + to_camera * s);
}

HeightfieldScene::Segment HeightfieldScene::segment(const Vector3f& o, const Vector3f& d) const {
    auto exit_time = [](float p, float dir, float size) {
        return dir > 0 ? (size - p) / dir : dir < 0 ? -p / dir : kInf;
    };
    float tx = exit_time(o.x(), d.x(), float(width_));
    float ty = exit_time(o.y(), d.y(), float(height_));
    float tz = d.z() > 0   ? (max_z_ + slab_margin_ - o.z()) / d.z()
               : d.z() < 0 ? (min_z_ - slab_margin_ - o.z()) / d.z()
                           : kInf;
    Segment s;
    s.origin = o;
    s.exit = std::min(tx, ty);
    s.last = tz <= s.exit;
    float end = s.last ? std::max(tz, 0.0f) : s.exit;
    // Reaching a little past the tile edge is harmless (no geometry lies beyond it) and
    // closes the crack between this segment and the next.
    s.tfar = end * 1.0001f + epsilon_;
    return s;
}

void HeightfieldScene::wrap_at_exit(Vector3f& o, const Vector3f& d, float t) const {
    auto exit_time = [](float p, float dir, float size) {
        return dir > 0 ? (size - p) / dir : dir < 0 ? -p / dir : kInf;
    };
    float tx = exit_time(o.x(), d.x(), float(width_));
    float ty = exit_time(o.y(), d.y(), float(height_));
    o += d * t;
    if (tx <= t) o.x() = d.x() > 0 ? 0.0f : float(width_);
    if (ty <= t) o.y() = d.y() > 0 ? 0.0f : float(height_);
    o.x() = std::clamp(o.x(), 0.0f, float(width_));
    o.y() = std::clamp(o.y(), 0.0f, float(height_));
}

SurfaceHit HeightfieldScene::make_hit(const Vector3f& origin, const Vector3f& direction, float t,
                                      float ngx, float ngy, float ngz, float travelled) const {
    SurfaceHit h;
    h.position = origin + direction * t;
    h.normal = Vector3f(ngx, ngy, ngz).normalized();
    if (h.normal.z() < 0) h.normal = -h.normal;
    h.distance = travelled + t;
    return h;
}

std::optional<SurfaceHit> HeightfieldScene::intersect(Vector3f origin, const Vector3f& d) const {
    origin = wrap(origin);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    float travelled = 0;
    for (int n = 0; n < kMaxSegments; ++n) {
        Segment s = segment(origin, d);
        RTCRayHit rh;
        init_ray(rh.ray, origin, d, s.tfar);
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_, &context, &rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
            return make_hit(origin, d, rh.ray.tfar, rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z,
                            travelled);
        if (s.last) return std::nullopt;
        wrap_at_exit(origin, d, s.exit);
        travelled += s.exit;
    }
    return std::nullopt;
}

void HeightfieldScene::intersect(const RayPacket8& rays, std::optional<SurfaceHit>* hits) const {
    alignas(32) int valid[8];
    alignas(32) RTCRayHit8 rh;
    Segment segments[8];
    for (int k = 0; k < 8; ++k) {
        bool used = k < rays.count;
        valid[k] = used ? -1 : 0;
        Vector3f o = used ? wrap(rays.origins[k]) : Vector3f::Zero();
        Vector3f d = used ? rays.directions[k] : Vector3f(0, 0, -1);
        segments[k] = segment(o, d);
        set_lane(rh.ray, k, o, d, segments[k].tfar);
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect8(valid, scene_, &context, &rh);
    for (int k = 0; k < rays.count; ++k) {
        const Segment& s = segments[k];
        const Vector3f& d = rays.directions[k];
        if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
            hits[k] = make_hit(s.origin, d, rh.ray.tfar[k], rh.hit.Ng_x[k], rh.hit.Ng_y[k],
                               rh.hit.Ng_z[k], 0.0f);
        } else if (s.last) {
            hits[k] = std::nullopt;
        } else {
            Vector3f o = s.origin;
            wrap_at_exit(o, d, s.exit);
            hits[k] = intersect(o, d);
            if (hits[k]) hits[k]->distance += s.exit;
        }
    }
}

void HeightfieldScene::occluded(const RayPacket8& rays, bool* blocked) const {
    alignas(32) int valid[8];
    alignas(32) RTCRay8 r;
    Segment segments[8];
    for (int k = 0; k < 8; ++k) {
        bool used = k < rays.count && rays.directions[k].z() > 0;
        valid[k] = used ? -1 : 0;
        Vector3f o = used ? wrap(rays.origins[k]) : Vector3f::Zero();
        Vector3f d = used ? rays.directions[k] : Vector3f(0, 0, 1);
        segments[k] = segment(o, d);
        set_lane(r, k, o, d, segments[k].tfar);
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcOccluded8(valid, scene_, &context, &r);
    for (int k = 0; k < rays.count; ++k) {
        const Segment& s = segments[k];
        if (!valid[k] || r.tfar[k] < 0) {
            blocked[k] = true;  // below the horizon, or hit in the first tile
        } else if (s.last) {
            blocked[k] = false;
        } else {
            Vector3f o = s.origin;
            wrap_at_exit(o, rays.directions[k], s.exit);
            blocked[k] = occluded(o, rays.directions[k]);
        }
    }
}

bool HeightfieldScene::occluded(Vector3f origin, const Vector3f& d) const {
    if (d.z() <= 0) return true;
    origin = wrap(origin);
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    for (int n = 0; n < kMaxSegments; ++n) {
        Segment s = segment(origin, d);
        RTCRay ray;
        init_ray(ray, origin, d, s.tfar);
        rtcOccluded1(scene_, &context, &ray);
        if (ray.tfar < 0) return true;  // Embree marks an occluded ray with tfar = -inf
        if (s.last) return false;
        wrap_at_exit(origin, d, s.exit);
    }
    return true;
}

}  // namespace btf
