// out_of_core_bench: the out-of-core fit of an 81 × 81 set (6561 samples) RGB, generated
// directly into a packed store (a low-rank multilinear signal plus noise), with a memory
// budget smaller than the tensor. Prints the time to read the store once (slab by slab, as
// the fit reads it; just before and just after the fit, the disk's speed drifting), the
// streamed fit at ranks (16, 12), its ratio to (passes × one read) — target ≤ 1.5 — and the
// fit's own peak RSS against the budget plus the model; from the disk (direct reads, as for
// a store larger than memory), and again from the page cache when the store fits in half
// the machine's memory.
// Usage: bench_out_of_core [SIZE=128] [MEMORY_MB=256] [DIR=/work/scratch]
//   SIZE=512 is the Bonn-style full size (10.3 GB as half floats: check `df -h` first).
#include <fmt/format.h>
#include <sys/statvfs.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "bench/bench_timing.h"
#include "fitting/packed_fit.h"
#include "fitting/packed_source.h"
#include "fitting/packed_tensor.h"

using namespace btf;

namespace {

// A "Vm...:" figure of /proc/self/status in MiB (0 where there is none).
double resident_mib(const char* field) {
    std::FILE* f = std::fopen("/proc/self/status", "r");
    if (!f) return 0;
    char line[256];
    double kib = 0;
    const size_t n = std::strlen(field);
    while (std::fgets(line, sizeof line, f))
        if (std::strncmp(line, field, n) == 0 && line[n] == ':') kib = std::atof(line + n + 1);
    std::fclose(f);
    return kib / 1024.0;
}

// Resets VmHWM to the current RSS (Linux >= 4.0), so the peak is the fit's own.
void reset_peak_rss() {
    if (std::FILE* f = std::fopen("/proc/self/clear_refs", "w")) {
        std::fputs("5", f);
        std::fclose(f);
    }
}

}  // namespace
using btf::bench::Clock;
using btf::bench::median;
using btf::bench::seconds_since;
namespace fs = std::filesystem;

int main(int argc, char** argv) {
    const int size = argc > 1 ? std::max(16, std::atoi(argv[1])) : 128;
    const size_t memory = size_t(argc > 2 ? std::max(16, std::atoi(argv[2])) : 256) << 20;
    const fs::path dir = argc > 3 ? fs::path(argv[3]) : fs::path("/work/scratch");
    const int V = 81, L = 81, C = 3, R = 8;
    const size_t P = size_t(size) * size * C;
    const double bytes = double(V) * L * double(P) * 2;
    fs::create_directories(dir);
    struct statvfs st {};
    if (::statvfs(dir.c_str(), &st) == 0 && double(st.f_bavail) * st.f_frsize < bytes * 1.2) {
        std::printf("out_of_core_bench: %s has %.1f GB free, the store needs %.1f GB\n",
                    dir.c_str(), double(st.f_bavail) * st.f_frsize / 1e9, bytes / 1e9);
        return 1;
    }
    const fs::path file = dir / fmt::format("ooc_bench_{}.pack", ::getpid());
    std::printf(
        "out_of_core_bench: %d x %d samples of %dx%d RGB, %.2f GB as half floats, "
        "budget %.0f MB\n",
        V, L, size, size, bytes / 1e9, double(memory) / 1e6);

    // D[v, l, p] = sum_r A[v, r] B[l, r] C[p, r] + noise (rank-8 signal).
    std::mt19937 rng(7);
    std::normal_distribution<float> g;
    std::vector<float> A(size_t(V) * R), B(size_t(L) * R);
    for (float& x : A) x = g(rng);
    for (float& x : B) x = g(rng);
    auto t0 = Clock::now();
    write_packed_tensor(
        file, V, L, size, size, C, PackDtype::Half, 512, [&](size_t b, float* runs) {
            const size_t p0 = b * 512, len = std::min<size_t>(512, P - p0);
            std::vector<float> c(len * R);
            for (size_t k = 0; k < len; ++k)
                for (int r = 0; r < R; ++r)
                    c[k * R + size_t(r)] =
                        float(std::sin(0.001 * double(p0 + k) * (r + 1) + r) / (1 + r));
            for (int v = 0; v < V; ++v)
                for (int l = 0; l < L; ++l) {
                    float* run = runs + (size_t(v) * L + size_t(l)) * 512;
                    float w[R];
                    for (int r = 0; r < R; ++r) w[r] = A[size_t(v) * R + r] * B[size_t(l) * R + r];
                    uint64_t s = (uint64_t(b) << 32) ^ uint64_t(v * L + l);
                    for (size_t k = 0; k < len; ++k) {
                        float x = 3;
                        for (int r = 0; r < R; ++r) x += w[r] * c[k * R + size_t(r)];
                        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
                        run[k] = x + 0.01f * float(double(s >> 11) * 0x1.0p-53 - 0.5);
                    }
                }
        });
    std::printf("generated and packed in %.1f s\n", seconds_since(t0));

    const PackedTensor pack(file);
    // One read of the store, as the fit reads it: slab-sized reads (direct from the disk, or
    // through the page cache), into a buffer allocated once. `cold` drops the store from the
    // page cache first.
    const size_t chunk = slab_blocks_for(pack, memory);
    const auto read_once = [&](bool cold) {
        RawBlocks raw;
        if (cold) pack.drop_cached();
        const auto r0 = Clock::now();
        for (size_t b = 0; b < pack.block_count(); b += chunk)
            pack.read_blocks(b, std::min(chunk, pack.block_count() - b), raw, cold);
        return seconds_since(r0);
    };

    std::vector<Direction> views, lights;
    for (int i = 0; i < V; ++i)
        views.push_back(Direction::from_spherical(Degrees(75.0 * i / V), Degrees(37.0 * i)));
    for (int i = 0; i < L; ++i)
        lights.push_back(Direction::from_spherical(Degrees(75.0 * i / L), Degrees(53.0 * i)));
    TuckerOptions to;
    to.ranks = TuckerRanks{16, 12, 0};
    const double budget_mib = double(memory) / 1048576.0;

    // The fit from the disk (the store dropped behind every slab, as for a store larger than
    // the machine's memory), then from the page cache (the store read once beforehand).
    // The page cache holds a store of less than half the machine's memory beside the fit.
    const bool cacheable = bytes < double(physical_memory()) / 2;
    for (const bool cold : {true, false}) {
        if (!cold && !cacheable) {
            std::printf(
                "from the page cache: not measured (%.1f GB does not fit half of the "
                "machine's %.1f GB beside the fit)\n",
                bytes / 1e9, double(physical_memory()) / 1e9);
            continue;
        }
        // The read just before the fit and the one just after (the disk is shared and its
        // speed drifts): their mean is the baseline. From the cache: one read first, to fill it.
        if (!cold) read_once(cold);
        std::vector<double> reads = {read_once(cold)};
        if (cold) pack.drop_cached();
        PackedFitOptions fo;
        fo.memory = memory;
        fo.quiet = true;
        fo.force_stream = true;
        fo.page_cache = cold ? PageCacheUse::DropBehind : PageCacheUse::Keep;
        const double before_mib = resident_mib("VmRSS");
        reset_peak_rss();
        PackedFitReport rep;
        t0 = Clock::now();
        const TensorTexture model = fit_packed(pack, views, lights, to, fo, &rep);
        const double fit_s = seconds_since(t0);
        const double peak_mib = resident_mib("VmHWM");
        reads.push_back(read_once(cold));
        const double read_s = median(reads);
        std::printf("%s: read the store once: %.2f s before the fit, %.2f s after (%.2f GB/s)\n",
                    cold ? "from disk (O_DIRECT)" : "from the page cache", reads[0], reads[1],
                    bytes / read_s / 1e9);
        const double model_mib = double(model.tucker.basis.size()) * 4 / 1048576.0;
        std::printf(
            "  out-of-core fit ranks (16,12): %.2f s, %d passes of %zu slabs (%zu blocks "
            "each), %.2f s waiting for reads; PSNR %.2f dB\n",
            fit_s, rep.passes, rep.slabs, rep.slab_blocks, rep.read_wait_seconds,
            model.stats.psnr_db);
        std::printf("  fit / (passes x one read) = %.2f (target <= 1.5)\n",
                    fit_s / (rep.passes * read_s));
        std::printf(
            "  peak RSS during the fit %.0f MiB = %.0f MiB before it + %.0f MiB; budget %.0f MiB "
            "+ model %.0f MiB = %.0f MiB\n",
            peak_mib, before_mib, peak_mib - before_mib, budget_mib, model_mib,
            budget_mib + model_mib);
    }
    fs::remove(file);
    return 0;
}
