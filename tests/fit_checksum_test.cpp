// End-to-end: `btf fit` and `btf dataset pack` check every image against its checksum in the
// manifest before they use it, and say so when told to skip the check.
#include <fmt/format.h>
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "tests/btf_command.h"

namespace fs = std::filesystem;
using btf::test::run_btf;

TEST_CASE("btf fit: an image whose checksum differs from the manifest is refused") {
    fs::path root = btf::test::scratch_dir("fit_checksum");
    std::ofstream(root / "small.yaml") << btf::test::kSmallSampling;
    fs::path ds = root / "ds";
    auto r = run_btf(fmt::format("-q capture --no-rig --sampling {} --out {} --size 8 --spp 1",
                                 (root / "small.yaml").string(), ds.string()));
    REQUIRE(r.status == 0);
    std::string model = (root / "m.ttex").string();
    r = run_btf(fmt::format("-q fit {} --ranks 4,3 -o {}", ds.string(), model));
    INFO(r.output);
    REQUIRE(r.status == 0);

    // One byte of one image changed, the file still a valid EXR of the right size.
    fs::path image = ds / "images" / "v002_l003.exr";
    {
        std::fstream f(image, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(-1, std::ios::end);
        char c = 0;
        f.get(c);
        f.seekp(-1, std::ios::end);
        f.put(char(c ^ 0x01));
    }
    r = run_btf(fmt::format("-q fit {} --ranks 4,3 -o {}", ds.string(), model));
    INFO(r.output);
    CHECK(r.status == 1);
    CHECK_THAT(r.output, Catch::Contains("1 of 45 captured images do not match the manifest") &&
                             Catch::Contains("v002_l003.exr") &&
                             Catch::Contains("btf capture --resume " + ds.string()) &&
                             Catch::Contains("--no-verify"));

    r = run_btf(fmt::format("-q fit {} --ranks 4,3 -o {} --no-verify", ds.string(), model));
    INFO(r.output);
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("image checksums not checked (--no-verify)"));

    // Packing is the gate into the packed store: it checks the images the same way.
    r = run_btf(fmt::format("-q dataset pack {}", ds.string()));
    INFO(r.output);
    CHECK(r.status == 1);
    // It checks each file's bytes as it reads them (once); the one that differs stops it and
    // the whole check names them all.
    CHECK_THAT(r.output, Catch::Contains("1 of 45 captured images do not match the manifest") &&
                             Catch::Contains("v002_l003.exr") && Catch::Contains("--no-verify"));
    CHECK_FALSE(fs::exists(ds / "tensor.pack"));
    r = run_btf(fmt::format("-q dataset pack {} --no-verify", ds.string()));
    CHECK(r.status == 0);
    CHECK_THAT(r.output, Catch::Contains("image checksums not checked (--no-verify)"));
    // A fit from a current pack reads (and checks) the pack's blocks, not the images.
    r = run_btf(fmt::format("-q fit {} --ranks 4,3 -o {}", ds.string(), model));
    INFO(r.output);
    CHECK(r.status == 0);
}
