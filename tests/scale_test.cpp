// End to end through the real `btf` program: the packed tensor store (pack, verify, export),
// the out-of-core fit with a tiny --memory against the in-memory fit, half-float models, and
// hostile .ttex headers; the 2-rank MPI fit and render-only capture.
#include <fmt/format.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "core/sampling.h"
#include "dataset/checksum.h"
#include "dataset/dataset.h"
#include "dataset/test_support.h"
#include "fitting/packed_tensor.h"
#include "fitting/ttex.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"
#include "tests/btf_command.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

// Simulated coins at 32², half-float EXR (as captures write them), three pairs excluded.
fs::path render_dataset(const fs::path& dir) {
    fs::remove_all(dir);
    const Sampling sampling = make_ring_sampling(
        "scale",
        {{Degrees(0), 1, Degrees(0)}, {Degrees(25), 6, Degrees(0)}, {Degrees(50), 6, Degrees(30)}},
        {{Degrees(0), 1, Degrees(0)}, {Degrees(40), 5, Degrees(10)}});
    RenderOptions ro;
    ro.size = 32;
    ro.spp = 1;
    const Renderer renderer(make_surface("coins:seed=3"), ro);
    Dataset d = make_dataset(dir, sampling, "simulated", "simulator coins:seed=3", 3,
                             renderer.image_width(), renderer.image_height(), 3);
    fs::create_directories(dir / "images");
    for (DatasetEntry& e : d.entries) {
        if ((e.view == 0 && e.light == 0) || (e.view == 4 && e.light == 2)) {
            e.status = SampleStatus::Excluded;
            e.reason = "camera and light too close";
            continue;
        }
        const Image image =
            renderer.render(e.view_requested, e.light_requested, uint64_t(e.view * 100 + e.light));
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, image, sample_attributes(d, e), {PixelFormat::Half, "zip"});
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    }
    write_dataset_manifest(d);
    return dir;
}

test::BtfRun run(const std::string& args) {
    return test::run_btf(args);
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

#ifdef BTF_MPIEXEC
/// `mpirun -np 2 btf ARGS`. As root, OpenMPI needs both variables; --oversubscribe: 2 ranks
/// on fewer cores.
test::BtfRun mpirun_btf(const std::string& args) {
    return test::run_shell(fmt::format(
        "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 {} --oversubscribe -np 2 {} {}",
        BTF_MPIEXEC, test::btf_program(), args));
}
#endif

float max_difference(const FloatBuffer& a, const FloatBuffer& b) {
    float m = 0;
    for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
    return m;
}

}  // namespace

TEST_CASE("btf dataset pack, verify and export, and btf fit streaming it with a tiny budget") {
    const fs::path root = test::scratch_dir("scale_pack");
    const fs::path ds = render_dataset(root / "ds");

    // In memory from the images: the reference.
    auto r = run(fmt::format("-q fit {} --ranks 5,4 --completion alternating --storage float -o {}",
                             ds.string(), (root / "mem.ttex").string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("completed 2 missing samples") != std::string::npos);

    r = run(fmt::format("-q dataset pack {} --memory 40K", ds.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("packed 76 images") != std::string::npos);
    CHECK(r.output.find("note:") == std::string::npos);  // half EXR packs exactly as half
    r = run(fmt::format("dataset verify {}", ds.string()));
    REQUIRE(r.status == 0);
    CHECK(r.output.find("packed tensor: ") != std::string::npos);
    CHECK(r.output.find("intact (6 blocks") != std::string::npos);

    // Streamed: a budget of a few blocks forces many slabs per pass.
    r = run(fmt::format(
        "fit {} --ranks 5,4 --completion alternating --storage float --memory 300K -o {}",
        ds.string(), (root / "ooc.ttex").string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("streamed ") != std::string::npos);
    CHECK(r.output.find("pass 1 of 4 (completion start)") != std::string::npos);
    CHECK(r.output.find("ETA") != std::string::npos);
    const TensorTexture a = read_ttex(root / "mem.ttex"), b = read_ttex(root / "ooc.ttex");
    CHECK(a.stats.completion_iterations == b.stats.completion_iterations);
    CHECK(b.tucker.U_view.isApprox(a.tucker.U_view, 1e-4f));
    CHECK(b.tucker.U_light.isApprox(a.tucker.U_light, 1e-4f));
    CHECK(max_difference(a.tucker.basis, b.tucker.basis) < 1e-3f * float(a.stats.peak));
    CHECK(b.stats.psnr_db == Approx(a.stats.psnr_db).epsilon(1e-3));

    // Streamed with the default held-out choice: between the simple fills, in one pass here
    // (the budget holds both fills), said so, reported over the measured samples.
    r = run(fmt::format("fit {} --ranks 5,4 --storage float --memory 300K -o {}", ds.string(),
                        (root / "heldout.ttex").string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("note: out of core and under MPI the fill is chosen between") !=
          std::string::npos);
    CHECK(r.output.find("pass 1 of 4 (completion: choosing the fill)") != std::string::npos);
    CHECK(r.output.find("pass 4 of 4 (basis)") != std::string::npos);
    CHECK(r.output.find("over the 76 measured samples") != std::string::npos);
    CHECK_THAT(r.output, Catch::Contains("filled 2 missing samples (") &&
                             Catch::Contains("0 completion fits tried"));

    // Without a pack, a tensor over the budget is refused with what to do.
    fs::copy(ds / "dataset.yaml", root / "tmp.yaml");
    fs::rename(ds / kPackedTensorFile, root / "tensor.pack");
    r = run(fmt::format("fit {} --memory 300K -o {}", ds.string(), (root / "x.ttex").string()));
    CHECK(r.status == 2);
    CHECK_THAT(r.output, Catch::Contains("--memory: the tensor needs") &&
                             Catch::Contains("btf dataset pack"));
    fs::rename(root / "tensor.pack", ds / kPackedTensorFile);

    // Export reads the pack: data.npy equals the export from the images byte for byte.
    r = run(fmt::format("-q dataset export {} -o {}", ds.string(), (root / "npy_pack").string()));
    REQUIRE(r.status == 0);
    fs::rename(ds / kPackedTensorFile, root / "tensor.pack");
    r = run(fmt::format("-q dataset export {} -o {}", ds.string(), (root / "npy_img").string()));
    REQUIRE(r.status == 0);
    fs::rename(root / "tensor.pack", ds / kPackedTensorFile);
    CHECK(slurp(root / "npy_pack" / "data.npy") == slurp(root / "npy_img" / "data.npy"));

    // A damaged block: verify names the pack and fails.
    {
        std::fstream f(ds / kPackedTensorFile, std::ios::in | std::ios::out | std::ios::binary);
        f.seekp(-100, std::ios::end);
        f.put('\x55');
    }
    r = run(fmt::format("dataset verify {}", ds.string()));
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::Contains("blocks damaged"));
}

TEST_CASE("btf fit --storage half: half the model file, the same PSNR") {
    const fs::path root = test::scratch_dir("scale_half");
    const fs::path ds = render_dataset(root / "ds");
    for (const char* s : {"half", "float"}) {
        const auto r = run(fmt::format("-q fit {} --ranks 6,5 --storage {} -o {}/{}.ttex",
                                       ds.string(), s, root.string(), s));
        INFO(r.output);
        REQUIRE(r.status == 0);
        CHECK(r.output.find(fmt::format("{} basis", s)) != std::string::npos);
    }
    const TensorTexture h = read_ttex(root / "half.ttex"), f = read_ttex(root / "float.ttex");
    CHECK(fs::file_size(root / "half.ttex") < fs::file_size(root / "float.ttex") * 6 / 10);
    CHECK(max_difference(h.tucker.basis, f.tucker.basis) <=
          0x1p-11f * 1.01f * *std::max_element(f.tucker.basis.begin(), f.tucker.basis.end()));
}

TEST_CASE("btf: a .ttex header claiming 2^20 views and rank 2^20 is one line, exit 2") {
    const fs::path root = test::scratch_dir("scale_hostile_ttex");
    std::string b = "BTFTTEX";
    b.push_back('\0');
    const auto put = [&](auto v) { b.append(reinterpret_cast<const char*>(&v), sizeof v); };
    put(uint32_t(2));
    put(uint32_t(0));
    for (int32_t v : {64, 64, 3}) put(v);
    put(uint32_t(3));
    b += "RGB";
    for (int32_t v : {1 << 20, 1 << 20, 1 << 20, 1 << 20, 0}) put(v);
    b.append(1000, '\0');
    const fs::path file = root / "hostile.ttex";
    std::ofstream(file, std::ios::binary) << b;
    const auto r = run(fmt::format("synth --model {} --view 30,0 --light 30,90 -o {}",
                                   file.string(), (root / "x.exr").string()));
    CHECK(r.status == 2);
    CHECK(r.output.rfind("btf: error: " + file.string() + ": the header claims 1048576 views", 0) ==
          0);
    CHECK(std::count(r.output.begin(), r.output.end(), '\n') == 1);
    CHECK(r.output.find("internal error") == std::string::npos);
}

TEST_CASE("btf fit under mpirun -np 2 gives the single-process model") {
#ifndef BTF_MPIEXEC
    WARN(
        "skipped: btf was built without MPI or mpirun is missing (scripts/install-deps.sh "
        "installs libopenmpi-dev and openmpi-bin)");
#else
    const fs::path root = test::scratch_dir("scale_mpi");
    const fs::path ds = render_dataset(root / "ds");
    auto r = run(fmt::format("-q dataset pack {}", ds.string()));
    REQUIRE(r.status == 0);
    r = run(fmt::format(
        "-q fit {} --ranks 5,4 --hooi 1 --completion-iterations 8 --completion alternating "
        "--storage float "
        "-o {}",
        ds.string(), (root / "one.ttex").string()));
    REQUIRE(r.status == 0);
    const test::BtfRun two = mpirun_btf(fmt::format(
        "fit {} --ranks 5,4 --hooi 1 --completion-iterations 8 --completion alternating "
        "--storage float -o {}",
        ds.string(), (root / "two.ttex").string()));
    const std::string& output = two.output;
    INFO(output);
    REQUIRE(two.status == 0);
    CHECK(output.find("rank 0 of 2: blocks [0, 3)") != std::string::npos);
    CHECK(output.find("rank 1 of 2: blocks [3, 6)") != std::string::npos);
    CHECK(output.find("wrote ") != std::string::npos);
    const TensorTexture a = read_ttex(root / "one.ttex"), b = read_ttex(root / "two.ttex");
    CHECK(a.stats.completion_iterations == b.stats.completion_iterations);
    CHECK(b.tucker.U_view.isApprox(a.tucker.U_view, 1e-4f));
    CHECK(b.tucker.U_light.isApprox(a.tucker.U_light, 1e-4f));
    CHECK(max_difference(a.tucker.basis, b.tucker.basis) < 1e-3f * float(a.stats.peak));
    CHECK(b.stats.psnr_db == Approx(a.stats.psnr_db).epsilon(1e-4));
    CHECK(b.stats.peak == a.stats.peak);

    // The held-out choice of the fill: the ranks score their pixels of the hidden samples,
    // sum the errors and gather the fills: the single-process streamed model.
    r = run(fmt::format("-q fit {} --ranks 5,4 --storage float --memory 300K -o {}", ds.string(),
                        (root / "one_heldout.ttex").string()));
    REQUIRE(r.status == 0);
    const test::BtfRun heldout =
        mpirun_btf(fmt::format("fit {} --ranks 5,4 --storage float -o {}", ds.string(),
                               (root / "two_heldout.ttex").string()));
    INFO(heldout.output);
    REQUIRE(heldout.status == 0);
    const TensorTexture c = read_ttex(root / "one_heldout.ttex"),
                        e = read_ttex(root / "two_heldout.ttex");
    CHECK(e.stats.completion_fill == c.stats.completion_fill);
    CHECK(e.stats.completion_change == Approx(c.stats.completion_change).epsilon(1e-6));
    CHECK(max_difference(c.tucker.basis, e.tucker.basis) < 1e-3f * float(c.stats.peak));
    CHECK(e.stats.psnr_db == Approx(c.stats.psnr_db).epsilon(1e-4));
#endif
}

TEST_CASE("btf capture --no-rig under mpirun -np 2 gives the single-process dataset") {
#ifndef BTF_MPIEXEC
    WARN(
        "skipped: btf was built without MPI or mpirun is missing (scripts/install-deps.sh "
        "installs libopenmpi-dev and openmpi-bin)");
#else
    const fs::path root = test::scratch_dir("scale_mpi_capture");
    fs::remove_all(root);
    fs::create_directories(root);
    const fs::path sampling = root / "small.yaml";
    std::ofstream(sampling) << test::kSmallSampling;
    const std::string options =
        fmt::format("--sampling {} --size 32 --spp 2 --seed 7", sampling.string());
    const fs::path one = root / "one", two = root / "two";
    auto r = run(fmt::format("-q capture --no-rig {} -o {}", options, one.string()));
    REQUIRE(r.status == 0);

    // Rank 1 renders every second pair and sends it; rank 0 writes and journals them all.
    r = mpirun_btf(fmt::format("capture --no-rig {} -o {}", options, two.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("rank 1 of 2: rendered 22 pairs (0 failed)") != std::string::npos);
    CHECK(r.output.find("45 captured") != std::string::npos);
    const auto want = test::dataset_bytes(one);
    CHECK(test::dataset_bytes(two) == want);  // manifest, journal and every image

    // A resume under mpirun shares what is left: here six files lost since.
    int removed = 0;
    for (const auto& f : fs::directory_iterator(two / "images"))
        if (removed < 6 && f.path().filename().string().find("_l001") != std::string::npos) {
            fs::remove(f.path());
            ++removed;
        }
    REQUIRE(removed > 0);
    r = mpirun_btf(fmt::format("capture --resume {}", two.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find(fmt::format("{} captured", removed)) != std::string::npos);
    auto got = test::dataset_bytes(two), expected = want;
    got.erase("journal.log");  // the lost files are journaled again
    expected.erase("journal.log");
    CHECK(got == expected);

    // A rig capture is not shared: refused before anything is created.
    r = mpirun_btf(fmt::format("capture {} -o {}", (root / "schedule.yaml").string(),
                               (root / "rig").string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("btf: error: mpirun: only a render-only capture (--no-rig) is shared") !=
          std::string::npos);
    CHECK_FALSE(fs::exists(root / "rig"));
#endif
}
