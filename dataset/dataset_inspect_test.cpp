#include "dataset/dataset_inspect.h"

#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <fstream>

#include "dataset/checksum.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {
Dataset three_captured(const fs::path& dir) {
    Dataset d = make_dataset(dir, test::small_sampling(2, 2), "arm4", "test camera", 9, 3, 2, 3);
    write_dataset_manifest(d);
    int n = 0;
    for (auto& e : d.entries) {
        if (n++ == 3) break;
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, Image(3, 2, 3, float(n)), sample_attributes(d, e));
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    }
    write_dataset_manifest(d);
    return read_dataset(dir);
}
}  // namespace

TEST_CASE("inspect: info summarises sampling, size and counts") {
    fs::path dir = test::fresh_dir("info");
    std::string info = describe_dataset(three_captured(dir));
    CHECK_THAT(info, Catch::Contains("small: 2 views x 2 lights = 4 pairs"));
    CHECK_THAT(info, Catch::Contains("views   theta:count 0:1 30:1"));
    CHECK_THAT(info, Catch::Contains("images    3x2, 3 channels"));
    CHECK_THAT(info, Catch::Contains("captured  3 (75.0 %)"));
    CHECK_THAT(info, Catch::Contains("missing   1"));
    CHECK_THAT(info, Catch::Contains("seed      9"));
}

TEST_CASE("inspect: verify finds changed, absent, undecodable and stray files") {
    fs::path dir = test::fresh_dir("verify");
    Dataset d = three_captured(dir);
    VerifyOptions options;
    options.quiet = true;
    options.decode_images = true;
    VerifyReport ok = verify_dataset(d, options);
    CHECK(ok.intact());
    CHECK_FALSE(ok.complete());
    CHECK(ok.checked == 3);
    CHECK(ok.missing == 1);

    // one flipped byte, one deleted file, a stray temporary left by a crash
    std::string bytes = test::read_bytes(dir / "images/v000_l000.exr");
    bytes[bytes.size() / 2] ^= 1;
    std::ofstream(dir / "images/v000_l000.exr", std::ios::binary) << bytes;
    fs::remove(dir / "images/v000_l001.exr");
    std::ofstream(dir / "images/.v001_l001.tmp-1-0.exr") << "half";
    VerifyReport bad = verify_dataset(d, options);
    REQUIRE(bad.problems.size() == 2);
    CHECK_THAT(bad.problems[0], Catch::Contains("v000_l000.exr (view 0 light 0): checksum"));
    CHECK_THAT(bad.problems[1], Catch::Contains("v000_l001.exr (view 0 light 1): file is missing"));
    REQUIRE(bad.stray_files.size() == 1);
    CHECK(bad.stray_files[0] == "images/.v001_l001.tmp-1-0.exr");
}

TEST_CASE("inspect: verify finds a sample taken elsewhere than its pair") {
    fs::path dir = test::fresh_dir("offpair");
    Dataset d = three_captured(dir);
    VerifyOptions vo;
    vo.quiet = true;
    REQUIRE(verify_dataset(d, vo).complete() == false);  // one missing
    REQUIRE(verify_dataset(d, vo).intact());
    // The light of the second sample was at 10 degrees for a 45-degree pair.
    DatasetEntry& e = d.entries[1];
    e.light_achieved = Direction::from_spherical(Degrees(10), e.light_requested.phi_deg());
    VerifyReport r = verify_dataset(d, vo);
    REQUIRE(r.problems.size() == 1);
    CHECK_THAT(r.problems[0], Catch::Contains(fmt::format("(view {} light {})", e.view, e.light)) &&
                                  Catch::Contains("the light was at theta=10.00") &&
                                  Catch::Contains("35.00 deg from the pair's theta=45.00"));
    CHECK(r.bad_pairs.size() == 1);
    // Step-sized differences are not problems.
    e.light_achieved = Direction::from_spherical(Degrees(45.0125), e.light_requested.phi_deg());
    CHECK(verify_dataset(d, vo).intact());
}

TEST_CASE("inspect: verify sums up achieved against nominal directions and warns past 1 deg") {
    fs::path dir = test::fresh_dir("deviation");
    Dataset d = three_captured(dir);
    VerifyOptions vo;
    vo.quiet = true;
    VerifyReport exact = verify_dataset(d, vo);
    CHECK(exact.deviation.samples == 3);
    CHECK(exact.deviation.max_view_deg < 1e-6);
    CHECK(exact.warnings.empty());
    // A measuring camera: the second sample's camera 0.4 deg off, the third's light 1.5 deg
    // off (taken where it is filed, but off the grid the fit assumes).
    DatasetEntry& a = d.entries[1];
    a.view_achieved = Direction::from_spherical(a.view_requested.theta_deg() + Degrees(0.4),
                                                a.view_requested.phi_deg());
    DatasetEntry& b = d.entries[2];
    b.light_achieved = Direction::from_spherical(b.light_requested.theta_deg() - Degrees(1.5),
                                                 b.light_requested.phi_deg());
    VerifyReport r = verify_dataset(d, vo);
    CHECK(r.intact());
    CHECK(r.deviation.max_view_deg == Approx(0.4).margin(1e-6));
    CHECK(r.deviation.mean_view_deg == Approx(0.4 / 3).margin(1e-6));
    CHECK(r.deviation.max_light_deg == Approx(1.5).margin(1e-6));
    CHECK(r.deviation.over_warning == 1);
    REQUIRE(r.warnings.size() == 1);
    CHECK_THAT(r.warnings[0], Catch::Contains("1 of 3 captured samples") &&
                                  Catch::Contains("more than 1.00 deg") &&
                                  Catch::Contains("light up to 1.50 deg"));
    // Far off is not a warning but a problem: filed under the wrong pair.
    b.light_achieved = Direction::from_spherical(b.light_requested.theta_deg() - Degrees(4),
                                                 b.light_requested.phi_deg());
    CHECK(verify_dataset(d, vo).problems.size() == 1);
}
