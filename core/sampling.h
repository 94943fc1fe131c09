// Hemisphere sampling sets: the view and light directions a BTF is measured at, built from
// rings of constant polar angle (the tensortextures-777 default, bonn-81, or a YAML file).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "core/angle.h"
#include "core/direction.h"

namespace btf {

/// The most directions a ring may hold (0.1 degree apart).
inline constexpr int kMaxRingCount = 3600;
/// The most view (or light) directions of one sampling: bonn-81 has 81, and the planner's
/// cost table grows with the square of the pairs.
inline constexpr int kMaxSamplingDirections = 4096;
/// The most (view, light) pairs of one sampling (a manifest of this many entries is ~250 MB).
inline constexpr size_t kMaxSamplingPairs = size_t(1) << 20;

/// One sample direction with its id (its index in the sampling's list).
struct SampleDirection {
    int id = 0;
    Direction direction;
};

/// A ring of `count` directions at polar angle `theta`, azimuths evenly spaced from
/// phi = phi_offset. A ring at theta = 0 holds exactly one direction (the normal).
struct Ring {
    Degrees theta;
    int count = 1;
    Degrees phi_offset;
};

/// A named set of view directions and light directions; every (view, light) pair is a sample.
struct Sampling {
    std::string name;
    std::vector<SampleDirection> views, lights;  ///< ids 0..n-1 in ring order

    /// Number of (view, light) pairs.
    size_t pair_count() const { return views.size() * lights.size(); }
};

/// The directions of one ring, in order of increasing azimuth from the offset.
std::vector<Direction> ring_directions(const Ring& ring);

/// Builds a sampling from ring lists (ids in ring order). Throws InputError for a ring
/// with theta outside [0, 90), count outside [1, kMaxRingCount], a phi_offset that is not finite,
/// more than one direction at theta = 0, or more than kMaxSamplingDirections directions a side or
/// kMaxSamplingPairs pairs in all.
Sampling make_ring_sampling(std::string name, const std::vector<Ring>& views,
                            const std::vector<Ring>& lights);

/// The built-in presets: "tensortextures-777", "bonn-81".
std::vector<std::string> sampling_preset_names();

/// The rings of a preset (views and lights); throws InputError for an unknown name.
struct RingLists {
    std::vector<Ring> views, lights;
};
RingLists sampling_preset_rings(const std::string& name);

/// Parses a YAML ring-list document (strict; `source` names it in messages):
///   name: my-set            # optional, default: the file's stem
///   views:  [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 6, phi_offset_deg: 15}]
///   lights: [{theta_deg: 45, count: 8}]
Sampling parse_sampling_yaml(const std::string& text, const std::string& source);

/// A preset name, or a YAML ring-list file. Throws InputError naming the file, line and key.
Sampling load_sampling(const std::string& name_or_file);

/// Rings of `count` directions halfway (in elevation) between successive distinct
/// elevations of `directions`, ring i's azimuths turned by 0.37 i of a step from `phase`.
/// Directions on a single ring give one ring halfway up to it (at least 5 degrees).
std::vector<Ring> between_rings(const std::vector<SampleDirection>& directions, int count,
                                Degrees phase);

/// Held-out directions between the samples of `sampling`: rings of 3 views and of 2 lights
/// at the elevations halfway between its rings (between_rings), at most 12 views and 6
/// lights picked evenly from them (a small set, quick to render).
Sampling heldout_sampling(const Sampling& sampling);

}  // namespace btf
