#include "core/image.h"

#include <catch2/catch.hpp>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <vector>

#include "core/error.h"
#include "core/exr_header_check.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {
fs::path temp_dir(const std::string& name) {
    fs::path p = fs::temp_directory_path() / ("btf_core_test_" + name);
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

/// An EXR file's first attribute's size field (after the magic, the version, its name and
/// type) made to claim 1.9 GB, as a fuzzed file did: OpenEXR would allocate it.
template <class Bytes>
void claim_huge_first_attribute(Bytes& bytes) {
    size_t at = 8;
    while (bytes[at] != 0) ++at;
    ++at;
    while (bytes[at] != 0) ++at;
    ++at;
    const int32_t claim = 1946157056;
    std::memcpy(bytes.data() + at, &claim, 4);
}

}  // namespace

TEST_CASE("Image: float EXR round trip keeps pixels and header attributes") {
    fs::path dir = temp_dir("exr");
    Image img(5, 3, 3);
    for (size_t i = 0; i < img.size(); ++i) img.data()[i] = float(i) * 0.125f;
    ImageAttributes attrs{
        {"btf:view_theta_deg", 30.0}, {"btf:seed", 7}, {"btf:surface", std::string("coins")}};
    write_image(dir / "a.exr", img, attrs, {PixelFormat::Float, "zip"});
    ImageAttributes back;
    Image r = read_image(dir / "a.exr", &back);
    REQUIRE(r.width() == 5);
    REQUIRE(r.height() == 3);
    REQUIRE(r.channels() == 3);
    CHECK(r.values() == img.values());
    CHECK(std::get<double>(back.at("btf:view_theta_deg")) == Approx(30.0));
    CHECK(std::get<int>(back.at("btf:seed")) == 7);
    CHECK(std::get<std::string>(back.at("btf:surface")) == "coins");
    // no temporary files are left behind
    int n = 0;
    for (auto& e : fs::directory_iterator(dir)) n += e.is_regular_file();
    CHECK(n == 1);
}

TEST_CASE("Image: reading a missing or corrupt file names the file") {
    fs::path dir = temp_dir("bad");
    CHECK_THROWS_WITH(read_image(dir / "nope.exr"), Catch::Contains("nope.exr"));
    {
        std::FILE* f = std::fopen((dir / "junk.exr").c_str(), "wb");
        std::fputs("not an image", f);
        std::fclose(f);
    }
    CHECK_THROWS_AS(read_image(dir / "junk.exr"), InputError);
}

TEST_CASE("Image: an EXR attribute claiming more bytes than the file is refused at once") {
    fs::path dir = temp_dir("exr_claim");
    Image img(4, 4, 3, 0.5f);
    write_image(dir / "a.exr", img, {{"btf:surface", std::string("coins")}});
    std::ifstream in(dir / "a.exr", std::ios::binary);
    std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    in.close();
    REQUIRE(is_openexr(bytes.data(), bytes.size()));
    CHECK(openexr_header_problem(bytes.data(), bytes.size(), bytes.size()).empty());
    claim_huge_first_attribute(bytes);
    std::ofstream(dir / "b.exr", std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    CHECK_THAT(openexr_header_problem(bytes.data(), bytes.size(), bytes.size()),
               Catch::Contains("claims 1946157056 bytes, beyond the file's"));
    const auto t0 = std::chrono::steady_clock::now();
    CHECK_THROWS_AS(read_image(dir / "b.exr"), InputError);
    CHECK_THROWS_WITH(read_image_info(dir / "b.exr"),
                      Catch::Contains("b.exr") && Catch::Contains("claims 1946157056 bytes"));
    CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(1));
    // A header longer than what was read is left to OpenEXR; a file that ends in one is not.
    CHECK(openexr_header_problem(bytes.data(), 10, bytes.size()).empty());
    CHECK_THAT(openexr_header_problem(bytes.data(), 10, 10), Catch::Contains("file's end"));
}

TEST_CASE("Image: writing into a missing folder fails cleanly") {
    Image img(2, 2, 1);
    CHECK_THROWS_WITH(write_image("/nonexistent-btf/x.exr", img),
                      Catch::Contains("does not exist"));
}

TEST_CASE("Image: an 8-bit sRGB preview PNG reads back") {
    Image img(3, 1, 1);
    img.at(1, 0, 0) = 0.5f;
    fs::path dir = temp_dir("png");
    write_preview_png(dir / "p.png", img);
    Image back = read_image(dir / "p.png");
    CHECK(back.width() == 3);
    CHECK(back.channels() == 1);
    CHECK(back.at(1, 0, 0) == Approx(188 / 255.0));  // stored encoded, read as stored
}

TEST_CASE("Image: a file's bytes in memory decode as the file does, hostile headers refused") {
    fs::path dir = temp_dir("bytes");
    Image img(6, 4, 3);
    for (size_t i = 0; i < img.size(); ++i) img.data()[i] = float(i) * 0.25f;
    write_image(dir / "a.exr", img, {}, {PixelFormat::Float, "zip"});
    write_preview_png(dir / "p.png", img);
    for (const char* name : {"a.exr", "p.png"}) {
        std::ifstream in(dir / name, std::ios::binary);
        const std::string bytes((std::istreambuf_iterator<char>(in)), {});
        INFO(name);
        CHECK(read_image_bytes(dir / name, bytes).values() == read_image(dir / name).values());
        // Cut short: an error naming the file, not a crash.
        CHECK_THROWS_WITH(read_image_bytes(dir / name, std::string_view(bytes).substr(0, 40)),
                          Catch::Contains(name));
    }
    // The header check runs on the bytes: an attribute claiming 1.9 GB is refused at once.
    std::ifstream in(dir / "a.exr", std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), {});
    claim_huge_first_attribute(bytes);
    CHECK_THROWS_WITH(read_image_bytes(dir / "a.exr", bytes),
                      Catch::Contains("a.exr") && Catch::Contains("claims 1946157056 bytes"));
}
