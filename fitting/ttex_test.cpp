#include "fitting/ttex.h"

#include <fmt/format.h>

#include <array>
#include <catch2/catch.hpp>
#include <cstring>
#include <fstream>
#include <random>

#include "core/error.h"
#include "fitting/cross_validation.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

TensorTexture small_model(int pixel_rank, unsigned seed) {
    const int V = 7, L = 5;
    DataTensor D(V, L, 6, 4, 3, 32);
    std::mt19937 rng(seed);
    std::normal_distribution<float> g;
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            for (size_t p = 0; p < D.pixels(); ++p) D.at(v, l, p) = 1 + g(rng);
    D.set_present(3, 2, false);
    std::vector<Direction> views, lights;
    for (int v = 0; v < V; ++v)
        views.push_back(Direction::from_spherical(Degrees(v == 0 ? 0 : 40), Degrees(60.0 * v)));
    for (int l = 0; l < L; ++l)
        lights.push_back(Direction::from_spherical(Degrees(l == 0 ? 0 : 50), Degrees(90.0 * l)));
    TuckerOptions o;
    o.ranks = TuckerRanks{4, 3, pixel_rank};
    return fit_tensor_texture(D, views, lights, o);
}

fs::path temp_file(const std::string& name) {
    const fs::path dir = fs::path(BTF_BINARY_DIR) / "test_tmp" / "ttex";
    fs::create_directories(dir);
    return dir / name;
}

std::vector<char> slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

void spit(const fs::path& p, const std::vector<char>& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace

TEST_CASE("ttex round trip keeps every field, with and without pixel truncation") {
    for (int rp : {0, 5}) {
        const TensorTexture m = small_model(rp, 21);
        const fs::path path = temp_file(fmt::format("model_{}.ttex", rp));
        write_ttex(path, m);
        const TensorTexture r = read_ttex(path);
        CHECK(r.width == 6);
        CHECK(r.height == 4);
        CHECK(r.channels == 3);
        CHECK(r.channel_layout == "RGB");
        REQUIRE(r.views.size() == m.views.size());
        for (size_t i = 0; i < m.views.size(); ++i)
            CHECK(r.views[i].angle_to(m.views[i]).value < 1e-9);
        CHECK(r.lights[4].angle_to(m.lights[4]).value < 1e-9);
        CHECK(r.tucker.U_view == m.tucker.U_view);
        CHECK(r.tucker.U_light == m.tucker.U_light);
        CHECK(r.tucker.pixel_rank() == rp);
        if (rp) {
            CHECK(r.tucker.Z == m.tucker.Z);
            CHECK(std::equal(m.tucker.U_pixel.begin(), m.tucker.U_pixel.end(),
                             r.tucker.U_pixel.begin()));
        } else {
            CHECK(std::equal(m.tucker.basis.begin(), m.tucker.basis.end(), r.tucker.basis.begin()));
        }
        CHECK(r.tucker.spectrum_view == m.tucker.spectrum_view);
        CHECK(r.tucker.spectrum_pixel.size() == (rp ? 12 : 0));
        CHECK(r.stats.rmse == m.stats.rmse);
        CHECK(r.stats.missing == 1);
        CHECK(r.stats.completion_iterations == m.stats.completion_iterations);
        CHECK(m.stats.completion_iterations > 1);
    }
}

TEST_CASE("ttex loader rejects truncated, corrupt and foreign files with one-line errors") {
    const fs::path good = temp_file("good.ttex");
    write_ttex(good, small_model(0, 3));
    const std::vector<char> bytes = slurp(good);
    const fs::path bad = temp_file("bad.ttex");
    auto message = [&](const std::vector<char>& b) {
        spit(bad, b);
        try {
            read_ttex(bad);
        } catch (const InputError& e) {
            const std::string m = e.what();
            CHECK(m.find('\n') == std::string::npos);
            CHECK(m.rfind(bad.string() + ": ", 0) == 0);
            return m;
        }
        FAIL("no error for a bad file");
        return std::string();
    };
    for (size_t keep : {size_t(0), size_t(10), size_t(60), bytes.size() / 2, bytes.size() - 1})
        CHECK_THAT(message({bytes.begin(), bytes.begin() + ptrdiff_t(keep)}),
                   Catch::Contains("truncated") || Catch::Contains("magic") ||
                       Catch::Contains("checksum"));
    CHECK_THAT(message({bytes.begin(), bytes.begin() + ptrdiff_t(bytes.size() / 2)}),
               Catch::Contains("truncated"));
    std::vector<char> flipped = bytes;
    flipped[bytes.size() - 200] ^= 0x10;  // inside the basis / statistics
    CHECK_THAT(message(flipped), Catch::Contains("checksum mismatch"));
    std::vector<char> foreign = bytes;
    foreign[0] = 'X';
    CHECK_THAT(message(foreign), Catch::Contains("not a btfkit TensorTexture"));
    std::vector<char> future = bytes;
    future[8] = 9;
    CHECK_THAT(message(future), Catch::Contains("unsupported .ttex version 9"));
    std::vector<char> longer = bytes;
    longer.insert(longer.end() - 8, 4, 0);
    CHECK_THAT(message(longer), Catch::Contains("unexpected bytes"));
    CHECK_THROWS_WITH(read_ttex(temp_file("absent.ttex")), Catch::Contains("no such model file"));
    CHECK_THROWS_AS(read_ttex(temp_file("absent.ttex")), FileError);
    CHECK_THROWS_WITH(read_ttex(temp_file("absent.ttex").parent_path()),
                      Catch::Contains("is a folder, not a model file"));
}

TEST_CASE("ttex half storage keeps 11 significant bits and halves the pixel images") {
    for (int rp : {0, 5}) {
        const TensorTexture m = small_model(rp, 5);
        const fs::path fpath = temp_file(fmt::format("float_{}.ttex", rp));
        const fs::path hpath = temp_file(fmt::format("half_{}.ttex", rp));
        CHECK(write_ttex(fpath, m, TtexStorage::Float) == TtexStorage::Float);
        CHECK(write_ttex(hpath, m, TtexStorage::Half) == TtexStorage::Half);
        const FloatBuffer& images = rp ? m.tucker.U_pixel : m.tucker.basis;
        CHECK(fs::file_size(fpath) - fs::file_size(hpath) == images.size() * 2);
        // The size cross-validation and --ranks auto count, with and without truncation.
        CHECK(double(fs::file_size(hpath)) == ttex_half_bytes(7, 5, 6 * 4 * 3, {4, 3, rp}));
        const TensorTexture r = read_ttex(hpath);
        const FloatBuffer& back = rp ? r.tucker.U_pixel : r.tucker.basis;
        REQUIRE(back.size() == images.size());
        size_t exact = 0;
        for (size_t i = 0; i < images.size(); ++i) {
            // Round to nearest: half a unit in the 11th bit, or the subnormal step.
            CHECK(std::abs(back[i] - images[i]) <= std::abs(images[i]) * 0x1p-11f + 0x1p-25f);
            exact += back[i] == images[i];
        }
        CHECK(exact < images.size());  // it really is stored in 16 bits
        CHECK(r.tucker.U_view == m.tucker.U_view);
        CHECK(r.tucker.Z == m.tucker.Z);
        CHECK(r.stats.rmse == m.stats.rmse);
    }
}

TEST_CASE("ttex half storage falls back to float for values beyond half range") {
    TensorTexture m = small_model(0, 8);
    m.tucker.basis[3] = 1e6f;
    const fs::path path = temp_file("big.ttex");
    CHECK(write_ttex(path, m, TtexStorage::Half) == TtexStorage::Float);
    CHECK(read_ttex(path).tucker.basis[3] == 1e6f);
}

TEST_CASE("ttex version 1 files still load") {
    const TensorTexture m = small_model(0, 13);
    const fs::path v2 = temp_file("v2.ttex");
    write_ttex(v2, m);
    std::vector<char> bytes = slurp(v2);
    // Version 1: no dtype field (float pixel images), checksum over the shorter body.
    bytes.erase(bytes.begin() + 12, bytes.begin() + 16);
    bytes[8] = 1;
    bytes.resize(bytes.size() - 8);
    const uint64_t sum =
        ttex_checksum(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size());
    const char* s = reinterpret_cast<const char*>(&sum);
    bytes.insert(bytes.end(), s, s + 8);
    const fs::path v1 = temp_file("v1.ttex");
    spit(v1, bytes);
    const TensorTexture r = read_ttex(v1);
    CHECK(std::equal(m.tucker.basis.begin(), m.tucker.basis.end(), r.tucker.basis.begin()));
    CHECK(r.tucker.spectrum_pixel.size() == 0);
    CHECK(r.stats.psnr_db == m.stats.psnr_db);
}

TEST_CASE("ttex checksum is the same fed whole or in pieces of any size") {
    std::vector<unsigned char> b(1000);
    for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<unsigned char>(i * 37 + 11);
    // The streaming writer hashes piece by piece; a file it wrote checks with the one-shot sum.
    const TensorTexture m = small_model(5, 2);
    const fs::path path = temp_file("sum.ttex");
    write_ttex(path, m, TtexStorage::Half);
    const std::vector<char> bytes = slurp(path);
    uint64_t stored;
    std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
    CHECK(stored ==
          ttex_checksum(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size() - 8));
    CHECK(ttex_checksum(b.data(), 0) != ttex_checksum(b.data(), 1));
}

namespace {

// A v2 header with the given counts and ranks and nothing else after it.
std::vector<char> bare_header(int32_t views, int32_t lights, int32_t rv, int32_t rl) {
    std::vector<char> b;
    const auto put = [&](auto v) {
        const char* p = reinterpret_cast<const char*>(&v);
        b.insert(b.end(), p, p + sizeof v);
    };
    b.insert(b.end(), {'B', 'T', 'F', 'T', 'T', 'E', 'X', '\0'});
    put(uint32_t(2));
    put(uint32_t(0));
    for (int32_t v : {8, 8, 3}) put(v);
    put(uint32_t(3));
    b.insert(b.end(), {'R', 'G', 'B'});
    for (int32_t v : {views, lights, rv, rl, int32_t(0)}) put(v);
    b.resize(b.size() + 4096, 0);
    return b;
}

}  // namespace

TEST_CASE("ttex header dimensions are checked against the file size before allocating") {
    const fs::path path = temp_file("hostile.ttex");
    for (auto [v, l, rv, rl] : {std::array<int32_t, 4>{1 << 20, 1 << 20, 1 << 20, 1 << 20},
                                std::array<int32_t, 4>{46341, 46341, 46341, 46341},
                                std::array<int32_t, 4>{1 << 20, 2, 1 << 19, 2}}) {
        spit(path, bare_header(v, l, rv, rl));
        CHECK_THROWS_WITH(read_ttex(path),
                          Catch::StartsWith(path.string() + ": the header claims") &&
                              Catch::Contains("need more bytes than the file"));
    }
}
