// Filling Embree ray structures (single rays and lanes of 8-wide packets) from Eigen vectors:
// shared by the heightfield scene and the shape scene.
#pragma once

#include <embree3/rtcore.h>

#include <Eigen/Core>

namespace btf {

/// A single ray origin + t·d, t in [0, tfar].
inline void init_ray(RTCRay& ray, const Eigen::Vector3f& o, const Eigen::Vector3f& d, float tfar) {
    ray.org_x = o.x();
    ray.org_y = o.y();
    ray.org_z = o.z();
    ray.dir_x = d.x();
    ray.dir_y = d.y();
    ray.dir_z = d.z();
    ray.tnear = 0.0f;
    ray.tfar = tfar;
    ray.time = 0.0f;
    ray.mask = 0xFFFFFFFFu;
    ray.id = 0;
    ray.flags = 0;
}

/// Fills lane k of a packet (rays of RTCRayHit8 and RTCRay8 share their layout).
inline void set_lane(RTCRay8& r, int k, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
                     float tfar) {
    r.org_x[k] = o.x();
    r.org_y[k] = o.y();
    r.org_z[k] = o.z();
    r.dir_x[k] = d.x();
    r.dir_y[k] = d.y();
    r.dir_z[k] = d.z();
    r.tnear[k] = 0.0f;
    r.tfar[k] = tfar;
    r.time[k] = 0.0f;
    r.mask[k] = 0xFFFFFFFFu;
    r.id[k] = unsigned(k);
    r.flags[k] = 0;
}

}  // namespace btf
