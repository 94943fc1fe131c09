// Surface: a heightfield with its materials and the canonical spec that made it, from the
// built-in procedural surfaces or a user height map (plus optional albedo map).
#pragma once

#include <string>
#include <vector>

#include "simulator/heightfield.h"
#include "simulator/surface_spec.h"

namespace btf {

struct Surface {
    Heightfield field;
    /// Physical size of one texel (user maps; 1 for procedural surfaces): heights in the
    /// field are in texels, i.e. physical height / texel_size.
    double texel_size = 1.0;
    /// Canonical spec with every parameter spelled out: make_surface(spec) rebuilds it.
    std::string spec;
};

/// Builds a surface from a spec string ("coins:seed=7", "vgroove:slope_deg=45,period=16",
/// "heightmap:file=h.png,albedo_map=a.png,texel_size=0.1,height_scale=0.02") or from a YAML
/// file (a path ending in .yaml/.yml with `type:` and the parameters as keys).
/// Throws InputError naming the parameter or file for bad input.
Surface make_surface(const std::string& spec);
/// Builds a surface from an already parsed spec (consumes its parameters).
Surface make_surface(SurfaceSpec spec);

/// Names of the built-in surface types.
std::vector<std::string> surface_type_names();

}  // namespace btf
