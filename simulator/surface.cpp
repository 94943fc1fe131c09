#include "simulator/surface.h"

#include <fmt/format.h>

#include <cmath>

#include "core/error.h"
#include "core/image.h"
#include "simulator/procedural.h"

namespace btf {

namespace {

constexpr int kMaxSize = 16384;

Surface from_height_map(SurfaceSpec& spec) {
    std::filesystem::path file = spec.file("file");
    std::filesystem::path albedo_file = spec.file("albedo_map");
    double texel_size = spec.number("texel_size", 1.0, 1e-12, 1e12);
    double height_scale = spec.number("height_scale", 1.0, -1e12, 1e12);
    float albedo = float(spec.number("albedo", 0.8, 0.0, 1.0));
    spec.finish();
    if (file.empty()) spec.fail("file", "missing: the height map to read");

    Image heights = read_image(file);
    if (heights.width() < 2 || heights.height() < 2)
        throw InputError(file.string(), fmt::format("height map is {} x {}; at least 2 x 2 needed",
                                                    heights.width(), heights.height()));
    if (heights.width() > kMaxSize || heights.height() > kMaxSize)
        throw InputError(file.string(), fmt::format("height map is {} x {}; at most {} per side",
                                                    heights.width(), heights.height(), kMaxSize));
    Image albedo_map;
    if (!albedo_file.empty()) {
        albedo_map = read_image(albedo_file);
        if (albedo_map.width() != heights.width() || albedo_map.height() != heights.height())
            throw InputError(albedo_file.string(),
                             fmt::format("albedo map is {} x {} but height map {} is {} x {}",
                                         albedo_map.width(), albedo_map.height(), file.string(),
                                         heights.width(), heights.height()));
    }

    Surface s;
    s.texel_size = texel_size;
    s.field = Heightfield(heights.width(), heights.height(), albedo);
    const int w = heights.width(), h = heights.height();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            // Image row 0 is the top; texture y points up.
            int j = h - 1 - y;
            float v = heights.at(x, y, 0);
            if (!std::isfinite(v))
                throw InputError(file.string(),
                                 fmt::format("height at pixel ({}, {}) is {}", x, y, v));
            s.field.height_at(x, j) = float(v * height_scale / texel_size);
            if (!albedo_map.empty()) {
                Rgb a;
                for (int c = 0; c < 3; ++c) {
                    float value = albedo_map.at(x, y, std::min(c, albedo_map.channels() - 1));
                    if (!std::isfinite(value) || value < 0)
                        throw InputError(
                            albedo_file.string(),
                            fmt::format("albedo at pixel ({}, {}) is {}", x, y, value));
                    a[c] = std::min(value, 1.0f);
                }
                s.field.albedo_at(x, j) = a;
            }
        }
    return s;
}

/// The tile size of a periodic test surface: a multiple of its period.
int tile_size(SurfaceSpec& spec, int period, int default_periods) {
    int size = spec.integer("size", default_periods * period, period, kMaxSize);
    if (size % period)
        spec.fail("size", fmt::format("{} is not a multiple of period {}", size, period));
    return size;
}

Surface from_procedural(SurfaceSpec& spec) {
    const std::string& name = spec.name();
    Surface s;
    if (name == "flat") {
        FlatParams p;
        p.size = spec.integer("size", p.size, 1, kMaxSize);
        p.albedo = spec.number("albedo", p.albedo, 0, 1);
        p.height = spec.number("height", p.height, -1e6, 1e6);
        spec.finish();
        s.field = make_flat(p);
    } else if (name == "vgroove") {
        VGrooveParams p;
        p.period = spec.integer("period", p.period, 2, kMaxSize);
        if (p.period % 2)
            spec.fail("period", fmt::format("{} is odd; the period must be even", p.period));
        p.size = tile_size(spec, p.period, 4);
        p.slope_deg = spec.number("slope_deg", p.slope_deg, 0, 85);
        p.albedo = spec.number("albedo", p.albedo, 0, 1);
        spec.finish();
        s.field = make_vgroove(p);
    } else if (name == "sinusoid") {
        SinusoidParams p;
        p.period = spec.integer("period", p.period, 2, kMaxSize);
        p.size = tile_size(spec, p.period, 2);
        p.amplitude = spec.number("amplitude", p.amplitude, 0, 1e6);
        p.albedo = spec.number("albedo", p.albedo, 0, 1);
        spec.finish();
        s.field = make_sinusoid(p);
    } else if (name == "block") {
        BlockParams p;
        p.size = spec.integer("size", p.size, 4, kMaxSize);
        p.width = spec.integer("width", p.width, 1, p.size - 2);
        p.height = spec.number("height", p.height, 0, 1e6);
        p.albedo_top = spec.number("albedo_top", p.albedo_top, 0, 1);
        p.albedo_base = spec.number("albedo_base", p.albedo_base, 0, 1);
        spec.finish();
        s.field = make_block(p);
    } else if (name == "coins") {
        CoinsParams p;
        p.seed = uint64_t(spec.integer("seed", int(p.seed), 0, 2147483647));
        p.size = spec.integer("size", p.size, 32, kMaxSize);
        p.count = spec.integer("count", p.count, 0, 1000);
        if (spec.has("roughness"))  // optional: the default spec stays as it was
            p.roughness = spec.number("roughness", p.roughness, 0.1, 4);
        spec.finish();
        s.field = make_coins(p);
    } else if (name == "corn") {
        CornParams p;
        p.seed = uint64_t(spec.integer("seed", int(p.seed), 0, 2147483647));
        p.size = spec.integer("size", p.size, 16, kMaxSize);
        p.rows = spec.integer("rows", p.rows, 1, p.size / 4);
        p.kernels = spec.integer("kernels", p.kernels, 1, p.size / 4);
        spec.finish();
        s.field = make_corn(p);
    } else {
        std::string known;
        for (const std::string& n : surface_type_names()) known += (known.empty() ? "" : ", ") + n;
        throw InputError(fmt::format("surface '{}'", name),
                         fmt::format("unknown surface type (known: {})", known));
    }
    return s;
}

bool is_yaml_path(const std::string& spec) {
    auto ends = [&](const char* suffix) {
        std::string s(suffix);
        return spec.size() > s.size() && spec.compare(spec.size() - s.size(), s.size(), s) == 0;
    };
    return spec.find(':') == std::string::npos && (ends(".yaml") || ends(".yml"));
}

}  // namespace

std::vector<std::string> surface_type_names() {
    return {"flat", "vgroove", "sinusoid", "block", "coins", "corn", "heightmap"};
}

Surface make_surface(SurfaceSpec spec) {
    Surface s = spec.name() == "heightmap" ? from_height_map(spec) : from_procedural(spec);
    s.spec = spec.canonical();
    return s;
}

Surface make_surface(const std::string& spec) {
    return make_surface(is_yaml_path(spec) ? SurfaceSpec::from_yaml_file(spec)
                                           : SurfaceSpec::parse(spec));
}

}  // namespace btf
