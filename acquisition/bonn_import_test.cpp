#include "acquisition/bonn_import.h"

#include <catch2/catch.hpp>

#include <cmath>

#include <fmt/format.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "dataset/dataset_inspect.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

TEST_CASE("bonn: names parse in any token order — partial names are errors") {
    auto a = parse_bonn_name("/x/sample_tl015_pl000_tv030_pv120.png");
    REQUIRE(a);
    CHECK(a->light_theta == 15);
    CHECK(a->light_phi == 0);
    CHECK(a->view_theta == 30);
    CHECK(a->view_phi == 120);
    auto b = parse_bonn_name("wool_tv075_pv337.5_tl060_pl015.jpg");
    REQUIRE(b);
    CHECK(b->view_phi == 337.5);
    CHECK(b->light_theta == 60);
    CHECK_FALSE(parse_bonn_name("README.txt"));
    CHECK_FALSE(parse_bonn_name("tlx_plain.png"));
    CHECK_THROWS_WITH(parse_bonn_name("s_tl015_pl000_tv030.png"),
                      Catch::Contains("s_tl015_pl000_tv030.png: Bonn-style name lacks pv"));
    CHECK_THROWS_WITH(parse_bonn_name("s_tl095_pl000_tv030_pv000.png"),
                      Catch::Contains("below the horizon"));
    CHECK_THROWS_WITH(parse_bonn_name("s_tl015_pl000_tv030_pv000_tv045.png"),
                      Catch::Contains("'tv' appears twice"));
}

TEST_CASE("bonn: a folder imports into a verified dataset with missing pairs") {
    fs::path src = test::fresh_dir("bonn_src"), dst = test::fresh_dir("bonn_dst") / "ds";
    // views: (0,0) (30,0) (30,180); lights: (15,0) (45,90); one pair absent
    struct P {
        int tv, pv, tl, pl;
    };
    std::vector<P> pairs = {
        {0, 0, 15, 0}, {0, 0, 45, 90}, {30, 0, 15, 0}, {30, 0, 45, 90}, {30, 180, 15, 0}};
    for (const P& p : pairs) {
        std::vector<uint8_t> px(4 * 2 * 3);
        for (size_t i = 0; i < px.size(); ++i) px[i] = uint8_t((p.tv + p.pv / 10 + p.tl + i) % 256);
        write_png8(src / fmt::format("wool_tl{:03d}_pl{:03d}_tv{:03d}_pv{:03d}.png", p.tl, p.pl,
                                     p.tv, p.pv),
                   4, 2, 3, px);
    }
    write_file_atomically(src / "notes.txt", "not an image\n");
    BonnImportOptions options;
    options.srgb = true;
    options.quiet = true;
    import_bonn_folder(src, dst, options);
    Dataset r = read_dataset(dst);
    CHECK(r.sampling.name == "imported:" + src.filename().string());
    REQUIRE(r.sampling.views.size() == 3);
    REQUIRE(r.sampling.lights.size() == 2);
    CHECK(r.sampling.views[2].direction.phi_deg().value == Approx(180));
    CHECK(r.count(SampleStatus::Captured) == 5);
    CHECK(r.count(SampleStatus::Missing) == 1);
    CHECK(r.find(2, 1)->status == SampleStatus::Missing);
    CHECK(r.find(2, 1)->reason == "not in the imported folder");
    CHECK(r.width == 4);
    CHECK(r.height == 2);
    // view 1 = (30, 0), light 1 = (45, 90): first byte 30 + 0 + 45 = 75, decoded from sRGB
    Image img = load_sample_image(r, *r.find(1, 1));
    float s = 75.0f / 255.0f;
    CHECK(img.at(0, 0, 0) == Approx(std::pow((s + 0.055f) / 1.055f, 2.4f)).epsilon(2e-3));
    VerifyOptions deep;
    deep.decode_images = true;
    deep.quiet = true;
    VerifyReport v = verify_dataset(r, deep);
    CHECK(v.intact());
    CHECK_FALSE(v.complete());
    CHECK(v.checked == 5);
    CHECK_THROWS_WITH(import_bonn_folder(src, dst, options),
                      Catch::Contains("not an empty folder"));

    write_png8(src / "wool_tl045_pl090_tv030_pv180.png", 3, 2, 3, std::vector<uint8_t>(18));
    CHECK_THROWS_WITH(import_bonn_folder(src, test::fresh_dir("bonn_dst2") / "ds", options),
                      Catch::Contains("wool_tl045_pl090_tv030_pv180.png: image is 3x2x3"));
}
