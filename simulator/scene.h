// HeightfieldScene: the Embree side of the simulator. One device with one error callback,
// a RTC_GEOMETRY_TYPE_GRID mesh of one heightfield tile built once, and ray queries on the
// infinite periodic surface: a ray is traced tile by tile, re-entering on the opposite
// edge, so grazing rays see the neighbouring tiles exactly.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "simulator/heightfield.h"

namespace btf {

/// An Embree device whose errors are collected by one callback and rethrown by check().
class EmbreeDevice {
  public:
    EmbreeDevice();
    ~EmbreeDevice();
    EmbreeDevice(const EmbreeDevice&) = delete;
    EmbreeDevice& operator=(const EmbreeDevice&) = delete;

    RTCDevice get() const { return device_; }
    /// Throws btf::Error with the first error Embree reported since the last check, if any.
    void check(const std::string& during) const;

  private:
    static void on_error(void* self, RTCError code, const char* message);
    RTCDevice device_ = nullptr;
    mutable std::mutex mutex_;
    mutable std::string first_error_;
};

/// Where a ray met the surface.
struct SurfaceHit {
    Eigen::Vector3f position;  ///< in the tile: x in [0, width], y in [0, height]
    Eigen::Vector3f normal;    ///< geometric unit normal, z > 0
    float distance = 0;        ///< along the ray from its origin
};

/// Up to eight rays traced as one Embree packet (coherent: nearby, near-parallel rays).
struct RayPacket8 {
    int count = 0;
    Eigen::Vector3f origins[8];
    Eigen::Vector3f directions[8];
};

class HeightfieldScene {
  public:
    explicit HeightfieldScene(const Heightfield& field);
    ~HeightfieldScene();
    HeightfieldScene(const HeightfieldScene&) = delete;
    HeightfieldScene& operator=(const HeightfieldScene&) = delete;

    /// First hit along origin + t * direction, t > 0, on the periodic surface.
    std::optional<SurfaceHit> intersect(Eigen::Vector3f origin,
                                        const Eigen::Vector3f& direction) const;
    /// The same for a packet: rtcIntersect8 for the first tile, single rays for the rest.
    void intersect(const RayPacket8& rays, std::optional<SurfaceHit>* hits) const;
    /// Whether anything blocks origin + t * direction, t > 0 (directions at or below the
    /// horizon are always blocked: the surface is infinite).
    bool occluded(Eigen::Vector3f origin, const Eigen::Vector3f& direction) const;
    /// The same for a packet: rtcOccluded8 for the first tile, single rays for the rest.
    void occluded(const RayPacket8& rays, bool* blocked) const;

    int width() const { return width_; }
    int height() const { return height_; }
    float min_z() const { return min_z_; }
    float max_z() const { return max_z_; }
    /// A point on the ray through base-plane point `base` along -`to_camera`, above all
    /// geometry, wrapped into the tile: where primary rays start.
    Eigen::Vector3f primary_origin(const Eigen::Vector3f& base,
                                   const Eigen::Vector3f& to_camera) const;
    /// Where secondary rays from a hit start: lifted straight up off the surface. On a
    /// heightfield "up" is above the surface wherever the hit lies, even when float rounding
    /// has put it a hair across a concave crease (an offset along the facet normal can then
    /// land under the neighbouring facet).
    Eigen::Vector3f lift(const Eigen::Vector3f& p) const {
        return p + Eigen::Vector3f(0, 0, epsilon_);
    }

    /// The Embree handles, for the benchmark's bare loop.
    RTCScene rtc_scene() const { return scene_; }

  private:
    struct Segment {
        Eigen::Vector3f origin;
        float tfar, exit;  // trace [0, tfar]; on a miss continue from t = exit (or stop if last)
        bool last;
    };
    Segment segment(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction) const;
    void wrap_at_exit(Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t) const;
    Eigen::Vector3f wrap(Eigen::Vector3f p) const;
    SurfaceHit make_hit(const Eigen::Vector3f& origin, const Eigen::Vector3f& direction, float t,
                        float ngx, float ngy, float ngz, float travelled) const;

    EmbreeDevice device_;
    RTCScene scene_ = nullptr;
    std::vector<float> vertices_;
    int width_ = 0, height_ = 0;
    float min_z_ = 0, max_z_ = 0, epsilon_ = 0, slab_margin_ = 0;
};

}  // namespace btf
