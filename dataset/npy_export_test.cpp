#include "dataset/npy_export.h"

#include <catch2/catch.hpp>

#include <cstdio>

#include "dataset/checksum.h"
#include "dataset/test_support.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {
/// Runs a command and returns its stdout.
std::string run(const std::string& command) {
    std::string out;
    FILE* p = ::popen(command.c_str(), "r");
    REQUIRE(p);
    char buf[4096];
    size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    int rc = ::pclose(p);
    INFO(out);
    REQUIRE(rc == 0);
    return out;
}
}  // namespace

TEST_CASE("npy: header layout follows the format 1.0 spec") {
    std::string h = npy_header("<f4", {3, 4});
    CHECK(h.size() % 64 == 0);
    CHECK(h.substr(0, 6) == "\x93NUMPY");
    CHECK(h[6] == 1);
    CHECK(h[7] == 0);
    CHECK(size_t(uint8_t(h[8])) + 256 * size_t(uint8_t(h[9])) == h.size() - 10);
    CHECK(h.back() == '\n');
    CHECK(h.find("'shape': (3, 4)") != std::string::npos);
    CHECK(npy_header("<f8", {5}).find("'shape': (5,)") != std::string::npos);
}

TEST_CASE("npy: export loads in numpy with the right values, NaN for missing samples") {
    fs::path dir = test::fresh_dir("npy"), out = test::fresh_dir("npy_out");
    Dataset d = make_dataset(dir, test::small_sampling(2, 3), "arm4", "test", 3, 5, 4, 3);
    write_dataset_manifest(d);
    for (auto& e : d.entries) {
        if (e.view == 1 && e.light == 2) {
            e.status = SampleStatus::Excluded;
            continue;
        }
        if (e.view == 0 && e.light == 1) continue;  // missing
        Image img(5, 4, 3);
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 5; ++x)
                for (int c = 0; c < 3; ++c)
                    img.at(x, y, c) = float(e.view * 1000 + e.light * 100 + y * 10 + x) + c * 0.25f;
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, img, sample_attributes(d, e), {PixelFormat::Float, "zip"});
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    }
    write_dataset_manifest(d);
    NpyExportOptions options;
    options.quiet = true;
    auto files = export_npy(read_dataset(dir), out, options);
    CHECK(files.size() == 5);

    std::string script =
        "import numpy as np, sys\n"
        "d = sys.argv[1]\n"
        "t = np.load(d + '/data.npy'); s = np.load(d + '/status.npy')\n"
        "v = np.load(d + '/view_directions.npy'); l = np.load(d + '/light_directions.npy')\n"
        "a = np.load(d + '/achieved_directions.npy')\n"
        "print(t.dtype, t.shape, s.dtype, s.shape, v.shape, l.shape, a.shape)\n"
        "print(t[1, 0, 3, 4, 2], t[0, 2, 0, 1, 0], int(np.isnan(t[0, 1]).all()),"
        " int(np.isnan(t[1, 2]).all()), int(np.isnan(t).sum()))\n"
        "print(s.tolist(), round(v[1, 0], 6), round(l[2, 1], 6), round(a[1, 1, 2], 6))\n";
    std::string py = (out / "check.py").string();
    FILE* f = std::fopen(py.c_str(), "w");
    std::fputs(script.c_str(), f);
    std::fclose(f);
    std::string got = run("/usr/bin/python3 " + py + " " + out.string());
    CHECK(got ==
          "float32 (2, 3, 4, 5, 3) int8 (2, 3) (2, 2) (3, 2) (2, 3, 4)\n"
          "1034.5 201.0 1 1 120\n"
          "[[0, 1, 0], [0, 0, 2]] 30.0 180.0 45.0\n");
}
