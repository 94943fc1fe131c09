// bench_mpi: the distributed paths on one machine, whole processes, one rank against two
// (`mpirun -np 2`) in the same run. On one machine the ranks share its cores, so the ratio
// to expect is about 1; the figures show that the work splits without loss and that the
// communication is small beside it.
//  1. Render-only capture of the default 777 set (`btf capture --no-rig`, the default
//     surface): wall time of each, and whether the two datasets are byte-identical.
//  2. The fit of that dataset from its packed store at ranks (12, 8): wall time of each, the
//     ranks' own lines (allreduce and gather seconds: time in the collectives, waiting for
//     the other rank included), and the largest difference between the two models' bases.
// Medians over REPEATS. Usage: bench_mpi [SIZE=128] [REPEATS=3] [SPP=1]
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "fitting/ttex.h"

#include "bench/bench_timing.h"
#include "bench/process_run.h"

using namespace btf;
using btf::bench::median;
using btf::bench::run_process;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

// The files of two dataset folders that differ (or exist in one only), the pack excluded.
std::vector<std::string> differing_files(const fs::path& a, const fs::path& b) {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(a)) {
        if (!e.is_regular_file()) continue;
        const fs::path rel = fs::relative(e.path(), a);
        if (rel == "tensor.pack") continue;
        if (!fs::exists(b / rel) || slurp(e.path()) != slurp(b / rel)) out.push_back(rel.string());
    }
    for (const auto& e : fs::recursive_directory_iterator(b))
        if (e.is_regular_file() && !fs::exists(a / fs::relative(e.path(), b)))
            out.push_back(fs::relative(e.path(), b).string());
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    const int size = argc > 1 ? std::max(16, std::atoi(argv[1])) : 128;
    const int repeats = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    const int spp = argc > 3 ? std::max(1, std::atoi(argv[3])) : 1;
    const std::string btf = BTF_EXE;
    // As root, OpenMPI needs both variables; --oversubscribe: 2 ranks whatever the cores.
    const std::string mpirun = fmt::format(
        "env OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 {} --oversubscribe -np 2",
        BTF_MPIEXEC);
    const fs::path root = fs::temp_directory_path() / fmt::format("btf_mpi_bench_{}", ::getpid());
    fs::remove_all(root);
    fs::create_directories(root);
    std::printf("mpi_bench: 777 samples at %dx%d, %d spp, %ld cores, medians of %d\n", size, size,
                spp, ::sysconf(_SC_NPROCESSORS_ONLN), repeats);

    const std::string capture = fmt::format(
        "-q capture --no-rig --sampling tensortextures-777 --size {} --spp {} --seed 3 -o", size,
        spp);
    std::vector<double> one, two;
    bool identical = true;
    for (int i = 0; i < repeats; ++i) {
        fs::remove_all(root / "one");
        fs::remove_all(root / "two");
        const auto a = run_process(fmt::format("{} {} {}", btf, capture, (root / "one").string()));
        const auto b =
            run_process(fmt::format("{} {} {} {}", mpirun, btf, capture, (root / "two").string()));
        if (!a.ok || !b.ok) {
            std::printf("mpi_bench: a capture failed (one rank ok=%d, two ranks ok=%d)\n", a.ok,
                        b.ok);
            return 1;
        }
        one.push_back(a.seconds);
        two.push_back(b.seconds);
        const std::vector<std::string> diff = differing_files(root / "one", root / "two");
        identical = identical && diff.empty();
        for (const std::string& f : diff) std::printf("    differs: %s\n", f.c_str());
    }
    std::printf(
        "render-only capture: one process %.2f s, mpirun -np 2 %.2f s: two ranks / one = %.2f; "
        "datasets %s\n",
        median(one), median(two), median(two) / median(one),
        identical ? "byte-identical" : "DIFFER");

    const fs::path ds = root / "one";
    if (!run_process(fmt::format("{} -q dataset pack {}", btf, ds.string())).ok) return 1;
    one.clear();
    two.clear();
    for (int i = 0; i < repeats; ++i) {
        const auto a = run_process(fmt::format("{} -q fit {} --ranks 12,8 -o {}", btf, ds.string(),
                                               (root / "one.ttex").string()));
        const auto b = run_process(fmt::format("{} {} fit {} --ranks 12,8 -o {}", mpirun, btf,
                                               ds.string(), (root / "two.ttex").string()),
                                   i == 0 ? "rank " : nullptr);
        if (!a.ok || !b.ok) {
            std::printf("mpi_bench: a fit failed (one rank ok=%d, two ranks ok=%d)\n", a.ok, b.ok);
            return 1;
        }
        one.push_back(a.seconds);
        two.push_back(b.seconds);
    }
    const TensorTexture a = read_ttex(root / "one.ttex"), b = read_ttex(root / "two.ttex");
    float diff = 0, peak = 0;
    for (size_t i = 0; i < a.tucker.basis.size() && i < b.tucker.basis.size(); ++i) {
        diff = std::max(diff, std::fabs(a.tucker.basis[i] - b.tucker.basis[i]));
        peak = std::max(peak, std::fabs(a.tucker.basis[i]));
    }
    std::printf(
        "fit from the pack, ranks (12,8): one process %.2f s, mpirun -np 2 %.2f s: two ranks / "
        "one = %.2f; largest basis difference %.2e (of values up to %.3g)\n",
        median(one), median(two), median(two) / median(one), double(diff), double(peak));
    fs::remove_all(root);
    return identical && a.tucker.basis.size() == b.tucker.basis.size() ? 0 : 1;
}
