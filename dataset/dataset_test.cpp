#include "dataset/dataset.h"

#include <catch2/catch.hpp>

#include <fstream>

#include "core/capture_header.h"
#include "core/error.h"
#include "dataset/checksum.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

Dataset captured_dataset(const fs::path& dir) {
    Dataset d = make_dataset(dir, test::small_sampling(3, 2), "arm4", "simulated: coins:seed=7",
                             12345678901234567ull, 4, 3, 3);
    write_dataset_manifest(d);
    DatasetEntry& e = *d.find(1, 1);
    e.view_achieved = Direction::from_spherical(Degrees(30.25), Degrees(0.5));
    Image img(4, 3, 3);
    for (size_t i = 0; i < img.size(); ++i) img.data()[i] = float(i) / 8.0f;
    e.file = sample_file_name(1, 1);
    write_image(dir / e.file, img, sample_attributes(d, e));
    e.checksum = file_checksum(dir / e.file);
    e.status = SampleStatus::Captured;
    d.find(2, 0)->status = SampleStatus::Excluded;
    d.find(2, 0)->reason = "camera and light 4.0 deg apart (< 6)";
    write_dataset_manifest(d);
    return d;
}

std::string rewrite(const fs::path& dir, const std::string& from, const std::string& to) {
    fs::path p = dir / "dataset.yaml";
    std::string text = test::read_bytes(p);
    size_t at = text.find(from);
    REQUIRE(at != std::string::npos);
    text.replace(at, from.size(), to);
    std::ofstream(p, std::ios::binary) << text;
    return text;
}

std::string read_error(const fs::path& dir) {
    try {
        read_dataset(dir);
    } catch (const Error& e) {
        CHECK(e.kind() == ErrorKind::Input);
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST_CASE("dataset: manifest round trip keeps every field") {
    fs::path dir = test::fresh_dir("roundtrip");
    Dataset d = captured_dataset(dir);
    Dataset r = read_dataset(dir);
    CHECK(r.rig_name == "arm4");
    CHECK(r.camera == "simulated: coins:seed=7");
    CHECK(r.seed == 12345678901234567ull);
    CHECK(r.width == 4);
    CHECK(r.height == 3);
    CHECK(r.channels == 3);
    CHECK(r.sampling.name == "small");
    REQUIRE(r.sampling.views.size() == 3);
    REQUIRE(r.sampling.lights.size() == 2);
    REQUIRE(r.entries.size() == 6);
    for (size_t i = 0; i < d.sampling.views.size(); ++i)
        CHECK(r.sampling.views[i].direction.angle_to(d.sampling.views[i].direction).value < 1e-12);
    const DatasetEntry* e = r.find(1, 1);
    REQUIRE(e);
    CHECK(e->status == SampleStatus::Captured);
    CHECK(e->file == "images/v001_l001.exr");
    CHECK(e->checksum == d.find(1, 1)->checksum);
    CHECK(e->view_achieved.theta_deg().value == Approx(30.25));
    CHECK(e->view_achieved.phi_deg().value == Approx(0.5));
    CHECK(e->view_requested.theta_deg().value == Approx(30));
    CHECK(r.find(2, 0)->status == SampleStatus::Excluded);
    CHECK(r.find(2, 0)->reason == "camera and light 4.0 deg apart (< 6)");
    CHECK(r.find(0, 0)->status == SampleStatus::Missing);
    CHECK(r.find(3, 0) == nullptr);
    CHECK(r.count(SampleStatus::Missing) == 4);

    Image img = load_sample_image(r, *e);
    CHECK(img.at(3, 2, 2) == Approx(35.0 / 8.0));
    CHECK_THROWS_AS(load_sample_image(r, *r.find(0, 0)), InputError);
    // writing what was read gives a manifest that reads back the same
    CHECK(read_dataset(dir).find(1, 1)->checksum == e->checksum);
}

TEST_CASE("dataset: sample images carry the angles and seed in the EXR header") {
    fs::path dir = test::fresh_dir("attrs");
    Dataset d = captured_dataset(dir);
    ImageAttributes attrs;
    read_image(dir / d.find(1, 1)->file, &attrs);
    CaptureHeader h = read_capture_header(attrs, "v001_l001.exr");
    CHECK(h.view_id == 1);
    CHECK(h.light_id == 1);
    CHECK(h.view.theta_deg().value == Approx(30.25));
    CHECK(h.light.theta_deg().value == Approx(45));
    CHECK(h.seed == 12345678901234567ull);  // beyond int range: stored as text
    CHECK(std::get<std::string>(attrs.at("btf:seed")) == "12345678901234567");
    CHECK(std::get<double>(attrs.at("btf:view_requested_theta_deg")) == Approx(30));
    CHECK(std::get<std::string>(attrs.at("btf:camera")) == "simulated: coins:seed=7");
}

TEST_CASE("dataset: the manifest text is deterministic") {
    fs::path a = test::fresh_dir("det_a"), b = test::fresh_dir("det_b");
    captured_dataset(a);
    captured_dataset(b);
    CHECK(test::read_bytes(a / "dataset.yaml") == test::read_bytes(b / "dataset.yaml"));
    CHECK(test::read_bytes(a / "images/v001_l001.exr") ==
          test::read_bytes(b / "images/v001_l001.exr"));
}

TEST_CASE("dataset: strict reading names the file, line and key") {
    struct Case {
        const char *from, *to, *expected;
    };
    // Each edit of a good manifest and the words its error must contain.
    const Case cases[] = {
        {"btfkit.dataset/1", "btfkit.dataset/9", "dataset.yaml:1: key 'format'"},
        {"seed:", "colour: red\nseed:", "dataset.yaml:4: unknown key 'colour'"},
        {"status: excluded", "status: lost", "key 'entries[4].status': 'lost' is not one of"},
        {", checksum: \"fnv1a64:", ", sum: \"", "a captured entry needs a checksum"},
        {", file: \"images/v001_l001.exr\"", "", "a captured entry needs a file"},
        {"\"images/v001_l001.exr\"", "\"../etc/passwd\"", "leaves the dataset folder"},
        {"  - {view: 2, light: 1", "#", "no entry for view 2 light 1"},
        {"{view: 2, light: 1", "{view: 2, light: 0", "listed twice"},
        {"{view: 2, light: 1", "{view: 7, light: 1", "7 is not a view id of the sampling (0..2)"},
        {"seed: 12345678901234567", "seed: -3", "key 'seed': expected an unsigned"},
        {"image: {", "image: {{", "dataset.yaml:5"},
        {"{id: 1, theta: 45", "{id: 1, theta: 95", "outside the hemisphere"},
    };
    for (const Case& c : cases) {
        fs::path dir = test::fresh_dir("strict");
        captured_dataset(dir);
        rewrite(dir, c.from, c.to);
        INFO(c.from << " -> " << c.to);
        CHECK_THAT(read_error(dir), Catch::Contains(c.expected));
    }
    CHECK_THAT(read_error(test::fresh_dir("strict") / "nope"),
               Catch::Contains("no such dataset folder"));
    CHECK_THROWS_AS(read_dataset(test::fresh_dir("strict") / "nope"), FileError);
}

TEST_CASE("dataset: an image of the wrong size is an input error") {
    fs::path dir = test::fresh_dir("size");
    Dataset d = captured_dataset(dir);
    write_image(dir / d.find(1, 1)->file, Image(5, 3, 3));
    CHECK_THROWS_WITH(load_sample_image(read_dataset(dir), *d.find(1, 1)),
                      Catch::Contains("image is 5x3x3, the dataset says 4x3x3"));
}

TEST_CASE("checksum: FNV-1a 64 reference values and file checksums") {
    // Published FNV-1a 64 test vectors.
    CHECK(fnv1a64("") == 0xcbf29ce484222325ull);
    CHECK(fnv1a64("a") == 0xaf63dc4c8601ec8cull);
    CHECK(fnv1a64("foobar") == 0x85944171f73967e8ull);
    fs::path dir = test::fresh_dir("checksum");
    std::string big(200000, 'x');
    big[123456] = 'y';
    std::ofstream(dir / "f", std::ios::binary) << big;
    CHECK(file_checksum(dir / "f") == bytes_checksum(big));
    CHECK_THROWS_AS(file_checksum(dir / "absent"), Error);
}

TEST_CASE("dataset: angle text is stable through a Direction") {
    // Deterministic pseudo-random directions, plus the poles, the seam and ring angles.
    uint64_t state = 42;
    auto next = [&] {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return double(state >> 11) / double(1ull << 53);
    };
    std::vector<std::pair<double, double>> angles = {{0, 0},      {90, 0},  {30, 359.999999999999},
                                                     {75, 337.5}, {15, 60}, {45, 22.5}};
    for (int i = 0; i < 2000; ++i) angles.push_back({next() * 90, next() * 360});
    for (auto [theta, phi] : angles) {
        Direction d = Direction::from_spherical(Degrees(theta), Degrees(phi));
        std::string t = format_degrees(d.theta_deg()), p = format_degrees(d.phi_deg());
        Direction again = Direction::from_spherical(Degrees(std::stod(t)), Degrees(std::stod(p)));
        INFO(theta << " " << phi << " -> " << t << " " << p);
        CHECK(format_degrees(again.theta_deg()) == t);
        CHECK(format_degrees(again.phi_deg()) == p);
    }
    CHECK(format_degrees(Degrees(-0.0)) == "0");
    CHECK(format_degrees(Direction::from_spherical(Degrees(30), Degrees(0)).theta_deg()) == "30");
}

TEST_CASE("dataset: a checked read decodes the file once read and names one that changed") {
    fs::path dir = test::fresh_dir("checked_read");
    Dataset d = captured_dataset(dir);
    const DatasetEntry& e = *d.find(1, 1);
    CHECK(load_checked_sample_image(d, e).values() == load_sample_image(d, e).values());
    // One byte changed: the checksum says so before anything is decoded.
    {
        std::fstream f(dir / e.file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(-1, std::ios::end);
        char c = 0;
        f.get(c);
        f.seekp(-1, std::ios::end);
        f.put(char(c ^ 0x01));
    }
    CHECK_THROWS_AS(load_checked_sample_image(d, e), ChecksumMismatch);
    CHECK_THROWS_WITH(
        load_checked_sample_image(d, e),
        Catch::Contains(e.file) && Catch::Contains("differs from the manifest's " + e.checksum));
    fs::remove(dir / e.file);
    CHECK_THROWS_WITH(load_checked_sample_image(d, e), Catch::Contains("no such file"));
    CHECK_THROWS_WITH(load_checked_sample_image(d, *d.find(0, 0)), Catch::Contains("has no image"));
}
