// Reading a sampling's list of directions from YAML, as dataset manifests and schedules
// store it: a sequence of {id, theta, phi} maps, ids counting up from 0, theta on the
// hemisphere, every error naming the file, line and key.
#pragma once

#include <string>
#include <vector>

#include "core/sampling.h"
#include "core/yaml_fields.h"

namespace btf {

/// The names a format gives the angles (in degrees) of each direction.
struct DirectionKeys {
    const char* theta = "theta";
    const char* phi = "phi";
};

/// The directions under `key` of `parent`: at least one, at most kMaxSamplingDirections.
std::vector<SampleDirection> read_direction_list(YamlMap& parent, const std::string& key,
                                                 const DirectionKeys& keys = {});

}  // namespace btf
