#include "core/direction_list_yaml.h"

#include <fmt/format.h>

#include "core/error.h"

namespace btf {

std::vector<SampleDirection> read_direction_list(YamlMap& parent, const std::string& key,
                                                 const DirectionKeys& keys) {
    YAML::Node list = parent.child(key);
    std::string path = parent.key_path(key);
    if (!list.IsSequence())
        throw InputError(yaml_where(parent.source(), list),
                         fmt::format("key '{}': expected a list of directions", path));
    if (list.size() > size_t(kMaxSamplingDirections))
        throw InputError(yaml_where(parent.source(), list),
                         fmt::format("key '{}': {} directions; at most {}", path, list.size(),
                                     kMaxSamplingDirections));
    std::vector<SampleDirection> out;
    for (size_t i = 0; i < list.size(); ++i) {
        YamlMap m(list[i], parent.source(), fmt::format("{}[{}]", path, i));
        int id = m.required<int>("id");
        if (id != int(i)) m.fail("id", fmt::format("expected id {} (ids count up from 0)", i));
        double theta = m.required<double>(keys.theta);
        double phi = m.number(keys.phi, -360, 360);
        if (!(theta >= 0 && theta <= 90))
            m.fail(keys.theta, fmt::format("{} is outside the hemisphere (0..90 degrees)", theta));
        m.finish();
        out.push_back(SampleDirection{id, Direction::from_spherical(Degrees(theta), Degrees(phi))});
    }
    if (out.empty())
        throw InputError(yaml_where(parent.source(), list),
                         fmt::format("key '{}': needs at least one direction", path));
    return out;
}

}  // namespace btf
