#include "fitting/packed_tensor.h"

#include <fmt/format.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "core/error.h"
#include "core/sampling.h"
#include "dataset/checksum.h"
#include "fitting/completion.h"
#include "fitting/dataset_tensor.h"
#include "fitting/packed_fit.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

// A dataset of low-rank random float images (9 views × 5 lights, 20 × 13 RGB: 780 values,
// two blocks of 512 — the second one partial), some pairs missing.
Dataset random_dataset(const std::string& name, std::vector<std::pair<int, int>> missing = {}) {
    const fs::path dir = fs::path(BTF_BINARY_DIR) / "test_tmp" / "packed" / name;
    fs::remove_all(dir);
    fs::create_directories(dir / "images");
    const Sampling sampling =
        make_ring_sampling("t", {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 8, Degrees(0)}},
                           {{Degrees(0), 1, Degrees(0)}, {Degrees(45), 4, Degrees(10)}});
    Dataset d = make_dataset(dir, sampling, "test", "random", 1, 20, 13, 3);
    std::mt19937 rng(99);
    std::normal_distribution<float> g;
    const size_t P = 20 * 13 * 3;
    std::vector<float> a(P * 3), b(9 * 3), c(5 * 3);
    for (float& x : a) x = g(rng);
    for (float& x : b) x = g(rng);
    for (float& x : c) x = g(rng);
    for (DatasetEntry& e : d.entries) {
        if (std::find(missing.begin(), missing.end(), std::make_pair(e.view, e.light)) !=
            missing.end())
            continue;
        Image image(20, 13, 3);
        for (size_t p = 0; p < P; ++p) {
            float v = 2;
            for (int r = 0; r < 3; ++r)
                v += a[p * 3 + r] * b[size_t(e.view) * 3 + r] * c[size_t(e.light) * 3 + r];
            image.data()[p] = v + 0.01f * g(rng);
        }
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, image, sample_attributes(d, e), {PixelFormat::Float, "zip"});
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    }
    write_dataset_manifest(d);
    return read_dataset(dir);
}

double max_difference(const FloatBuffer& a, const FloatBuffer& b) {
    double m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, double(std::fabs(a[i] - b[i])));
    return m;
}

}  // namespace

TEST_CASE("packed store round trip: every value equals the images'") {
    const Dataset d = random_dataset("roundtrip", {{2, 3}});
    const DatasetTensor images = load_dataset_tensor(d, true);
    for (PackDtype dtype : {PackDtype::Float, PackDtype::Half}) {
        PackOptions o;
        o.dtype = dtype;
        o.quiet = true;
        o.memory = 7 * 780 * 4;  // batches of 7 images: the transpose goes through chunks
        const PackReport r = pack_dataset(d, o);
        CHECK(r.batches == 7);
        CHECK(r.images == 44);
        const PackedTensor pack(d.dir / kPackedTensorFile);
        CHECK(pack.block_count() == 2);
        CHECK_FALSE(pack.present(2, 3));
        CHECK(pack.present(2, 2));
        CHECK(pack.damaged_blocks().empty());
        const DataTensor D = pack.load();
        for (int v = 0; v < 9; ++v)
            for (int l = 0; l < 5; ++l)
                for (size_t p = 0; p < D.pixels(); ++p) {
                    const float x = images.tensor.at(v, l, p);
                    const float expected = dtype == PackDtype::Float ? x : float(Eigen::half(x));
                    REQUIRE(D.at(v, l, p) == expected);
                }
        // The .npy export from the pack: NaN where not captured, the values elsewhere.
        const fs::path npy = d.dir / "from_pack.npy";
        export_pack_npy(pack, npy, 1000);
        std::ifstream in(npy, std::ios::binary);
        std::string bytes{std::istreambuf_iterator<char>(in), {}};
        const size_t header = bytes.size() - 45 * 780 * 4;
        CHECK(bytes.rfind("\x93NUMPY", 0) == 0);
        const auto value = [&](int v, int l, size_t p) {
            float x;
            std::memcpy(&x, bytes.data() + header + ((size_t(v) * 5 + l) * 780 + p) * 4, 4);
            return x;
        };
        CHECK(std::isnan(value(2, 3, 100)));
        CHECK(value(8, 4, 779) == D.at(8, 4, 779));
        CHECK(value(0, 1, 600) == D.at(0, 1, 600));
    }
}

TEST_CASE("packed store: a damaged block, a stale pack and a short file are named") {
    const Dataset d = random_dataset("damage");
    PackOptions o;
    o.quiet = true;
    pack_dataset(d, o);
    const fs::path file = d.dir / kPackedTensorFile;
    CHECK(verify_pack(d).ok);
    {
        std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(std::streamoff(fs::file_size(file) - 10));
        f.put('\x7f');
    }
    const PackVerdict bad = verify_pack(d);
    CHECK_FALSE(bad.ok);
    CHECK_THAT(bad.line, Catch::Contains("1 of 2 blocks damaged (first: block 1)"));
    {
        // A fit checks the blocks as it reads them: loaded whole, or streamed.
        const PackedTensor pack(file);
        const DatasetTensor mem = load_dataset_tensor(d, true);
        TuckerOptions to;
        to.ranks = TuckerRanks{2, 2, 0};
        for (bool stream : {false, true}) {
            PackedFitOptions fo;
            fo.quiet = true;
            fo.force_stream = stream;
            fo.memory = stream ? 1 : size_t(1) << 30;
            CHECK_THROWS_WITH(fit_packed(pack, mem.views, mem.lights, to, fo),
                              Catch::StartsWith(file.string() + ": ") &&
                                  Catch::Contains("block 1 of 2 does not match its checksum"));
        }
    }
    fs::resize_file(file, fs::file_size(file) - 1);
    CHECK_THROWS_WITH(PackedTensor(file),
                      Catch::StartsWith(file.string() + ": ") && Catch::Contains("different size"));
    pack_dataset(d, o);
    Dataset changed = d;
    changed.entries[4].checksum = "fnv1a64:0000000000000000";
    CHECK_THROWS_WITH(open_current_pack(changed), Catch::Contains("stale"));
}

TEST_CASE("packing resumes an interrupted run at its first unfinished batch") {
    const Dataset d = random_dataset("resume");
    PackOptions o;
    o.quiet = true;
    o.dtype = PackDtype::Float;
    o.memory = 10 * 780 * 4;
    int asked = 0;
    o.cancel = [&] { return ++asked > 25; };  // stops inside the third batch
    CHECK_THROWS_AS(pack_dataset(d, o), Cancelled);
    CHECK_FALSE(fs::exists(d.dir / kPackedTensorFile));
    CHECK(fs::exists(d.dir / "tensor.pack.progress"));
    o.cancel = {};
    const PackReport r = pack_dataset(d, o);
    CHECK(r.batches == 5);
    CHECK(r.batches_resumed >= 1);
    CHECK(r.images == 45 - r.batches_resumed * 10);
    CHECK_FALSE(fs::exists(d.dir / "tensor.pack.progress"));
    const DataTensor D = PackedTensor(d.dir / kPackedTensorFile).load();
    const DatasetTensor images = load_dataset_tensor(d, true);
    for (int v = 0; v < 9; ++v)
        for (int l = 0; l < 5; ++l)
            for (size_t p = 0; p < D.pixels(); p += 7)
                REQUIRE(D.at(v, l, p) == images.tensor.at(v, l, p));
}

TEST_CASE("out-of-core fit with a tiny budget equals the in-memory fit") {
    for (bool with_missing : {false, true}) {
        const Dataset d =
            random_dataset(with_missing ? "ooc_missing" : "ooc",
                           with_missing ? std::vector<std::pair<int, int>>{{1, 1}, {6, 4}}
                                        : std::vector<std::pair<int, int>>{});
        PackOptions o;
        o.quiet = true;
        o.dtype = PackDtype::Float;
        o.block = 64;  // 13 blocks: the tiny budget below streams them one per slab
        pack_dataset(d, o);
        const PackedTensor pack(d.dir / kPackedTensorFile);
        REQUIRE(pack.block_count() == 13);
        DatasetTensor mem = load_dataset_tensor(d, true);
        TuckerOptions to;
        to.ranks = TuckerRanks{3, 3, 0};
        to.hooi_sweeps = 1;
        to.completion_max_iterations = 5;
        to.completion = CompletionMethod::Alternating;  // what the streamed fit does
        const TensorTexture a = fit_tensor_texture(mem.tensor, mem.views, mem.lights, to);
        PackedFitOptions fo;
        fo.memory = 1;  // one block per slab
        fo.force_stream = true;
        fo.quiet = true;
        PackedFitReport rep;
        // Through the page cache, and dropping behind (direct reads where the filesystem
        // allows them, at offsets that are no multiple of a sector).
        for (PageCacheUse use : {PageCacheUse::Keep, PageCacheUse::DropBehind}) {
            fo.page_cache = use;
            const TensorTexture b = fit_packed(pack, mem.views, mem.lights, to, fo, &rep);
            CHECK(rep.streamed);
            CHECK(rep.dropped_behind == (use == PageCacheUse::DropBehind));
            CHECK(rep.slabs == 13);
            CHECK(rep.passes == (with_missing ? 1 + 5 * 5 : 5));
            CHECK(b.stats.missing == a.stats.missing);
            CHECK(b.stats.completion_iterations == a.stats.completion_iterations);
            CHECK(b.tucker.U_view.isApprox(a.tucker.U_view, 1e-4f));
            CHECK(b.tucker.U_light.isApprox(a.tucker.U_light, 1e-4f));
            CHECK(max_difference(b.tucker.basis, a.tucker.basis) < 1e-3);
            CHECK(b.stats.peak == Approx(a.stats.peak).epsilon(1e-6));
            CHECK(b.stats.psnr_db == Approx(a.stats.psnr_db).epsilon(1e-3));
        }
        // In memory when it fits: the same fit again.
        fo.force_stream = false;
        fo.memory = size_t(1) << 30;
        const TensorTexture c = fit_packed(pack, mem.views, mem.lights, to, fo, &rep);
        CHECK_FALSE(rep.streamed);
        CHECK(c.tucker.U_view.isApprox(a.tucker.U_view, 1e-5f));
    }
}

TEST_CASE("packed store: direct reads give the bytes buffered reads give") {
    const Dataset d = random_dataset("direct_read", {});
    PackOptions o;
    o.quiet = true;
    o.dtype = PackDtype::Half;
    o.block = 48;  // blocks of an odd number of bytes' worth of sectors
    pack_dataset(d, o);
    const PackedTensor pack(d.dir / kPackedTensorFile);
    std::vector<unsigned char> buffered;
    RawBlocks direct;
    for (size_t first = 0; first < pack.block_count(); ++first)
        for (size_t count : {size_t(1), size_t(3), pack.block_count() - first}) {
            count = std::min(count, pack.block_count() - first);
            pack.read_raw(first, count, buffered);
            pack.read_blocks(first, count, direct, true);
            REQUIRE(direct.size == buffered.size());
            CHECK(std::memcmp(direct.data, buffered.data(), buffered.size()) == 0);
        }
}

TEST_CASE("packed store: a store the page cache cannot hold beside the fit is dropped behind") {
    const size_t GiB = size_t(1) << 30;
    CHECK_FALSE(drops_behind(PageCacheUse::Auto, 8 * GiB, 4 * GiB, 24 * GiB));
    CHECK(drops_behind(PageCacheUse::Auto, 21 * GiB, 4 * GiB, 24 * GiB));
    CHECK(drops_behind(PageCacheUse::Auto, 1, 24 * GiB, 24 * GiB));
    CHECK(drops_behind(PageCacheUse::DropBehind, 1, 1, 24 * GiB));
    CHECK_FALSE(drops_behind(PageCacheUse::Keep, 100 * GiB, 4 * GiB, 24 * GiB));
}

TEST_CASE("out-of-core held-out completion fills with the better simple fill") {
    const std::vector<std::pair<int, int>> missing = {{1, 1}, {6, 4}};
    const Dataset d = random_dataset("ooc_heldout", missing);
    PackOptions o;
    o.quiet = true;
    o.dtype = PackDtype::Float;
    o.block = 64;
    pack_dataset(d, o);
    const PackedTensor pack(d.dir / kPackedTensorFile);
    DatasetTensor mem = load_dataset_tensor(d, true);
    const DataTensor& D = mem.tensor;
    const size_t P = D.pixels();

    // The choice worked out in memory with the same pieces: hidden samples, both fills for
    // them from the rest, scored; the better fill of each missing sample from every sample.
    std::vector<std::pair<int, int>> present;
    std::vector<char> measured(45, 1), known;
    for (auto [v, l] : missing) measured[size_t(v * 5 + l)] = 0;
    for (int v = 0; v < 9; ++v)
        for (int l = 0; l < 5; ++l)
            if (measured[size_t(v * 5 + l)]) present.emplace_back(v, l);
    const auto hidden = held_out_samples(present, missing.size(), 48);
    REQUIRE(hidden.size() == 2);
    known = measured;
    std::vector<std::pair<int, int>> rest;
    for (auto [v, l] : hidden) known[size_t(v * 5 + l)] = 0;
    for (auto s : present)
        if (known[size_t(s.first * 5 + s.second)]) rest.push_back(s);
    std::vector<float> mean(P), guess(P), truth(P);
    pixel_mean_fill(D, rest, mean.data());
    double mean_error = 0, neighbour_error = 0, energy = 0;
    for (auto [v, l] : hidden) {
        D.get_image(v, l, truth.data());
        REQUIRE(neighbour_fill(D, mem.views, mem.lights, known, v, l, guess.data()));
        for (size_t p = 0; p < P; ++p) {
            mean_error += std::pow(double(mean[p]) - truth[p], 2);
            neighbour_error += std::pow(double(guess[p]) - truth[p], 2);
            energy += double(truth[p]) * truth[p];
        }
    }
    const bool use_mean = mean_error < neighbour_error;
    DataTensor filled = D;
    pixel_mean_fill(D, present, mean.data());
    double present_energy = D.energy();
    for (auto [v, l] : missing) {
        if (!use_mean)
            REQUIRE(neighbour_fill(D, mem.views, mem.lights, measured, v, l, guess.data()));
        filled.set_image(v, l, use_mean ? mean.data() : guess.data());
        filled.set_present(v, l, true);
    }
    TuckerOptions to;
    to.ranks = TuckerRanks{3, 3, 0};
    const TensorTexture expect =
        fit_tensor_texture(static_cast<const DataTensor&>(filled), mem.views, mem.lights, to);

    // Both fills of the missing samples in the scoring pass (a budget that holds them), or
    // the chosen one in a second pass (a budget that does not).
    for (size_t memory : {size_t(1), size_t(64) << 20}) {
        PackedFitOptions fo;
        fo.memory = memory;
        fo.force_stream = true;
        fo.quiet = true;
        PackedFitReport rep;
        const TensorTexture got = fit_packed(pack, mem.views, mem.lights, to, fo, &rep);
        CHECK(rep.passes == (memory == 1 ? 2 + 3 : 1 + 3));
        CHECK(got.stats.completion_fill == (use_mean ? "pixel mean" : "neighbours"));
        CHECK(got.stats.completion_held_out == 2);
        CHECK(got.stats.completion_iterations == 0);
        CHECK(got.stats.completion_change ==
              Approx(std::sqrt((use_mean ? mean_error : neighbour_error) / energy)).epsilon(1e-6));
        CHECK(max_difference(got.tucker.basis, expect.tucker.basis) < 1e-3);
        // Statistics over the measured samples only.
        CHECK(got.stats.data_energy == Approx(present_energy).epsilon(1e-4));
        CHECK(got.stats.peak == Approx(D.max_abs(true)).epsilon(1e-6));
    }
}
