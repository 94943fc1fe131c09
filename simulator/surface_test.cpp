// Surface specs (strings and YAML), procedural surfaces and user height maps.
#include "simulator/surface.h"

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/image.h"
#include "simulator/procedural.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& name) {
    // Unique per process: other checkouts may run these tests at the same time.
    fs::path p =
        fs::temp_directory_path() / ("btf_surface_test_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

/// Writes a one-channel 16-bit image (PNG or TIFF) with OpenImageIO.
void write_u16(const fs::path& path, int w, int h, const std::vector<uint16_t>& pixels) {
    auto out = OIIO::ImageOutput::create(path.string());
    REQUIRE(out);
    OIIO::ImageSpec spec(w, h, 1, OIIO::TypeDesc::UINT16);
    REQUIRE(out->open(path.string(), spec));
    REQUIRE(out->write_image(OIIO::TypeDesc::UINT16, pixels.data()));
    out->close();
}
}  // namespace

TEST_CASE("SurfaceSpec: parameters, defaults and the canonical spec") {
    Surface s = make_surface("vgroove:slope_deg=30, period=8");
    CHECK(s.spec == "vgroove:period=8,size=32,slope_deg=30,albedo=0.8");
    CHECK(s.field.width() == 32);
    // The canonical spec rebuilds the same surface.
    Surface again = make_surface(s.spec);
    CHECK(again.field.heights() == s.field.heights());
    CHECK(make_surface("coins").spec == "coins:seed=1,size=256,count=14");
    CHECK(make_surface("coins:size=32,roughness=3").spec ==
          "coins:seed=1,size=32,count=14,roughness=3");
    CHECK_THROWS_WITH(make_surface("coins:roughness=9"), Catch::Contains("roughness"));
}

TEST_CASE("SurfaceSpec: bad parameters name the key") {
    CHECK_THROWS_WITH(make_surface("vgroove:slop=3"),
                      Catch::Contains("unknown key 'slop' for surface 'vgroove'") &&
                          Catch::Contains("slope_deg"));
    CHECK_THROWS_WITH(make_surface("vgroove:slope_deg=4x"),
                      Catch::Contains("key 'slope_deg': '4x' is not a finite number"));
    CHECK_THROWS_WITH(make_surface("vgroove:slope_deg=nan"), Catch::Contains("key 'slope_deg'"));
    CHECK_THROWS_WITH(make_surface("vgroove:slope_deg=89"), Catch::Contains("outside [0, 85]"));
    CHECK_THROWS_WITH(make_surface("vgroove:size=20,period=8"),
                      Catch::Contains("key 'size': 20 is not a multiple of period 8"));
    CHECK_THROWS_WITH(make_surface("coins:seed=1.5"),
                      Catch::Contains("key 'seed': '1.5' is not an integer"));
    CHECK_THROWS_WITH(make_surface("coins:seed=1,seed=2"),
                      Catch::Contains("key 'seed': given twice"));
    CHECK_THROWS_WITH(make_surface("coins:seed"), Catch::Contains("'seed' is not key=value"));
    CHECK_THROWS_WITH(make_surface("velvet"),
                      Catch::Contains("unknown surface type") && Catch::Contains("coins"));
    CHECK_THROWS_AS(make_surface(":seed=1"), InputError);
    CHECK_THROWS_WITH(make_surface("heightmap:texel_size=2"),
                      Catch::Contains("key 'file': missing"));
}

TEST_CASE("SurfaceSpec: the same parameters from a YAML file, errors with file:line") {
    fs::path dir = temp_dir("yaml");
    std::ofstream(dir / "groove.yaml") << "type: vgroove\nslope_deg: 30\nperiod: 8\n";
    CHECK(make_surface((dir / "groove.yaml").string()).spec ==
          "vgroove:period=8,size=32,slope_deg=30,albedo=0.8");
    std::ofstream(dir / "bad.yaml") << "type: vgroove\nslope_deg: 30\nperoid: 8\n";
    CHECK_THROWS_WITH(make_surface((dir / "bad.yaml").string()),
                      Catch::Contains("bad.yaml:3") && Catch::Contains("unknown key 'peroid'"));
    std::ofstream(dir / "list.yaml") << "type: vgroove\nslope_deg: [1, 2]\n";
    CHECK_THROWS_WITH(make_surface((dir / "list.yaml").string()), Catch::Contains("list.yaml:2"));
    CHECK_THROWS_WITH(make_surface((dir / "none.yaml").string()), Catch::Contains("none.yaml"));
}

TEST_CASE("Procedural surfaces: exact test profiles") {
    Heightfield v = make_vgroove({32, 8, 45, 0.5f});
    for (int i = 0; i <= 8; ++i)
        CHECK(v.height_at(i, 3) == Approx(-std::min(i, 8 - i)).margin(1e-5));
    CHECK(v.albedo_at(5, 5)[1] == 0.5f);
    Heightfield s = make_sinusoid({64, 32, 3.0, 0.8f});
    CHECK(s.height_at(8, 0) == Approx(3.0));
    CHECK(s.height_at(24, 7) == Approx(-3.0));
    Heightfield b = make_block({64, 16, 8, 1, 0});
    CHECK(b.height_at(24, 24) == 8.0f);
    CHECK(b.height_at(40, 40) == 8.0f);
    CHECK(b.height_at(23, 30) == 0.0f);
    CHECK(b.albedo_at(24, 24)[0] == 1.0f);
    CHECK(b.albedo_at(40, 30)[0] == 0.0f);
}

TEST_CASE("Procedural surfaces: coins and corn are deterministic, varied and tile") {
    Heightfield a = make_coins({128, 7, 10}), b = make_coins({128, 7, 10}),
                c = make_coins({128, 8, 10});
    CHECK(a.heights() == b.heights());
    CHECK(a.heights() != c.heights());
    // Metal (glossy) texels cover a good part of the tray; the cloth is darker than the coins.
    size_t metal = 0;
    double metal_albedo = 0, cloth_albedo = 0;
    for (int j = 0; j < 128; ++j)
        for (int i = 0; i < 128; ++i) {
            bool m = a.lobe_at(i, j) != 0;
            metal += m;
            (m ? metal_albedo : cloth_albedo) += a.albedo_at(i, j)[0];
        }
    double fraction = double(metal) / (128.0 * 128.0);
    CHECK(fraction > 0.2);
    CHECK(fraction < 0.8);
    CHECK(metal_albedo / double(metal) > 2 * cloth_albedo / double(128 * 128 - metal));
    CHECK(a.max_height() > 2.0f);  // coins stand proud of the cloth, rims higher still

    // Tiling: steps across the tile's edges are no larger than steps inside it.
    auto max_step = [](const Heightfield& f, bool across_edge) {
        float m = 0;
        for (int j = 0; j < f.height(); ++j) {
            if (across_edge)
                m = std::max(m, std::abs(f.height_at(f.width() - 1, j) - f.height_at(0, j)));
            else
                for (int i = 0; i + 1 < f.width(); ++i)
                    m = std::max(m, std::abs(f.height_at(i, j) - f.height_at(i + 1, j)));
        }
        return m;
    };
    CHECK(max_step(a, true) <= max_step(a, false));

    Heightfield corn = make_corn({96, 3, 8, 12});
    std::set<float> reds;
    for (int j = 0; j < 96; ++j)
        for (int i = 0; i < 96; ++i) reds.insert(corn.albedo_at(i, j)[0]);
    CHECK(reds.size() > 50);  // kernel-to-kernel and within-kernel colour variation
    CHECK(corn.max_height() > 2.0f);
    CHECK(max_step(corn, true) <= max_step(corn, false));
}

TEST_CASE("Height maps: 16-bit PNG and TIFF with texel size and height scale, flipped to y up") {
    fs::path dir = temp_dir("maps");
    const int w = 6, h = 4;
    std::vector<uint16_t> px(w * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) px[size_t(y * w + x)] = uint16_t(1000 * x + 10000 * y);
    for (const char* name : {"h.png", "h.tif"}) {
        write_u16(dir / name, w, h, px);
        // Heights in texels: value (0..1) * height_scale / texel_size.
        Surface s = make_surface("heightmap:file=" + (dir / name).string() +
                                 ",texel_size=0.5,height_scale=2");
        REQUIRE(s.field.width() == w);
        REQUIRE(s.field.height() == h);
        CHECK(s.texel_size == 0.5);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                double value = (1000.0 * x + 10000.0 * y) / 65535.0;
                // Image row y is texture row h - 1 - y.
                CHECK(s.field.height_at(x, h - 1 - y) == Approx(value * 2 / 0.5).epsilon(1e-4));
            }
        CHECK(s.field.albedo_at(0, 0)[0] == Approx(0.8f));
    }
    // An albedo map of the same size, any channel count; relative paths resolve against YAML.
    Image albedo(w, h, 3, 0.25f);
    albedo.at(1, 0, 2) = 0.75f;
    write_image(dir / "a.exr", albedo, {}, {PixelFormat::Float, "zip"});
    std::ofstream(dir / "map.yaml") << "type: heightmap\nfile: h.png\nalbedo_map: a.exr\n";
    Surface s = make_surface((dir / "map.yaml").string());
    CHECK(s.field.albedo_at(1, h - 1)[2] == 0.75f);
    CHECK(s.field.albedo_at(2, 2)[0] == 0.25f);
}
