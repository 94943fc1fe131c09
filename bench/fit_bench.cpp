// fit_bench: TensorTexture fitting and synthesis on the default 777 = 37 × 21 ensemble at
// 256² RGB (611 MB). Prints the time to read the tensor once (a parallel sum), the fit at
// ranks (12, 8) and its ratio to that read, synthesis ms/frame, and the same ST-HOSVD in
// numpy (Debian's python3-numpy, on the BLAS it reports: OpenBLAS once libopenblas0-pthread
// is installed) on the same data, with the ratio. Then whole processes, file in → model out:
// the tensor written as a dataset of half-float EXR images, `btf fit` from its packed store
// and from its images against numpy's HOSVD of its .npy export (wall time and peak RSS of
// each process, alternating), and packing against decoding the images once. Medians
// throughout. `bench_fit REPEATS BLOCK --no-process` skips the process part.
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/sampling.h"
#include "dataset/checksum.h"
#include "dataset/dataset.h"
#include "fitting/block_kernels.h"
#include "fitting/data_tensor.h"
#include "fitting/dataset_tensor.h"
#include "fitting/synthesis.h"
#include "fitting/tucker.h"

#include "bench/bench_timing.h"
#include "bench/process_run.h"

using namespace btf;
using btf::bench::Clock;
using btf::bench::cpu_seconds;
using btf::bench::median;
using btf::bench::ProcessRun;
using btf::bench::run_process;
using btf::bench::seconds_since;

namespace {

uint64_t mix(uint64_t x) {
    x ^= x >> 33;
    x *= 0xff51afd7ed558ccdULL;
    x ^= x >> 33;
    x *= 0xc4ceb9fe1a85ec53ULL;
    return x ^ (x >> 33);
}

// A realistic BTF-like tensor: a (16 × 10)-rank multilinear signal with a decaying spectrum
// over smooth-ish basis images, plus 1 % noise; deterministic.
DataTensor make_tensor(int V, int L, int size, size_t block) {
    DataTensor D(V, L, size, size, 3, block);
    const size_t P = D.pixels();
    const int rv = 16, rl = 10, M = rv * rl;
    std::mt19937 rng(1234);
    std::normal_distribution<float> g;
    Eigen::MatrixXf A(V, rv), B(L, rl);
    for (int i = 0; i < A.size(); ++i) A.data()[i] = g(rng);
    for (int i = 0; i < B.size(); ++i) B.data()[i] = g(rng);
    A.col(0).array() = A.col(0).array().abs() + 3;  // a strong positive mean image
    B.col(0).array() = B.col(0).array().abs() + 3;
    FloatBuffer basis(size_t(M) * P);
    tbb::parallel_for(0, M, [&](int k) {
        const double fx = 1 + k % 7, fy = 1 + k % 5, phase = 0.37 * k;
        float* img = basis.data() + size_t(k) * P;
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x)
                for (int c = 0; c < 3; ++c) {
                    const uint64_t h =
                        mix(uint64_t(k) << 40 ^ uint64_t(y) << 20 ^ uint64_t(x) << 2 ^ c);
                    const double smooth =
                        std::sin(fx * x * 0.05 + phase + c) * std::cos(fy * y * 0.04);
                    img[(size_t(y) * size + x) * 3 + c] =
                        float(0.7 * smooth + 0.3 * (double(h >> 11) * 0x1.0p-53 - 0.5));
                }
    });
    tbb::parallel_for(0, V * L, [&](int i) {
        const int v = i / L, l = i % L;
        std::vector<float> c(M);
        for (int r = 0; r < rv; ++r)
            for (int s = 0; s < rl; ++s)
                c[size_t(r) * rl + s] = A(v, r) * B(l, s) / float((1 + r) * (1 + s));
        std::vector<float> image(P);
        float* img = image.data();
        combine_rows(c.data(), M, basis.data(), P, img, P);
        uint64_t state = mix(uint64_t(i) + 99);
        for (size_t p = 0; p < P; ++p) {
            state = state * 6364136223846793005ULL + 1442695040888963407ULL;
            img[p] += 0.05f * float(double(state >> 11) * 0x1.0p-53 - 0.5);
        }
        D.set_image(v, l, img);
    });
    return D;
}

// The whole-process comparison on D written as a dataset folder.
void process_comparison(const DataTensor& D, int repeats) {
    namespace fs = std::filesystem;
    // BTF_BENCH_KEEP=DIR: the dataset is made there and kept (for measurements by hand).
    const char* keep = std::getenv("BTF_BENCH_KEEP");
    const fs::path root =
        keep ? fs::path(keep)
             : fs::temp_directory_path() / fmt::format("btf_fit_bench_process_{}", ::getpid());
    fs::remove_all(root);
    const fs::path dir = root / "ds";
    fs::create_directories(dir / "images");
    const Sampling sampling = load_sampling("tensortextures-777");
    Dataset d = make_dataset(dir, sampling, "bench", "synthetic", 1, D.width(), D.height(), 3);
    auto t0 = Clock::now();
    tbb::parallel_for(size_t(0), d.entries.size(), [&](size_t i) {
        DatasetEntry& e = d.entries[i];
        Image image(D.width(), D.height(), 3);
        D.get_image(e.view, e.light, image.data());
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, image, sample_attributes(d, e), {PixelFormat::Half, "zip"});
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    });
    write_dataset_manifest(d);
    std::printf("\nwhole processes: %zu half-float EXR images written in %.1f s\n",
                d.entries.size(), seconds_since(t0));
    const std::string btf = BTF_EXE;
    std::vector<double> decode;
    for (int i = 0; i < 2; ++i) {
        t0 = Clock::now();
        const DatasetTensor loaded = load_dataset_tensor(read_dataset(dir), true);
        decode.push_back(seconds_since(t0));
    }
    const ProcessRun exported = run_process(
        fmt::format("{} -q dataset export {} -o {}", btf, dir.string(), (root / "npy").string()));
    std::vector<double> pack_s;
    for (int i = 0; i < 2; ++i) {
        fs::remove(dir / "tensor.pack");
        pack_s.push_back(
            run_process(fmt::format("{} -q dataset pack {}", btf, dir.string())).seconds);
    }
    const double pack_mb = double(fs::file_size(dir / "tensor.pack")) / 1e6;
    std::printf(
        "decode the images once (in process, parallel): median %.2f s; btf dataset pack "
        "(process): median %.2f s = %.2f x one decode, %.0f MB packed (%.0f MB/s); "
        "npy export %.2f s\n",
        median(decode), median(pack_s), median(pack_s) / median(decode), pack_mb,
        pack_mb / median(pack_s), exported.seconds);

    const std::string script = std::string(BTF_SOURCE_DIR) + "/bench/fit_hosvd_numpy.py";
    std::vector<double> packed, images, numpy, packed_rss, images_rss, numpy_rss;
    for (int i = 0; i < repeats; ++i) {
        ProcessRun r = run_process(fmt::format("{} -q fit {} --ranks 12,8 -o {}", btf, dir.string(),
                                               (root / "packed.ttex").string()));
        packed.push_back(r.seconds);
        packed_rss.push_back(r.peak_mb);
        r = run_process(
            fmt::format("/usr/bin/python3 {} --process {} 12 8 {}", script,
                        (root / "npy" / "data.npy").string(), (root / "numpy_model").string()),
            i == 0 ? "numpy_" : "numpy_process");
        numpy.push_back(r.seconds);
        numpy_rss.push_back(r.peak_mb);
        fs::rename(dir / "tensor.pack", root / "tensor.pack");
        r = run_process(fmt::format("{} -q fit {} --ranks 12,8 -o {}", btf, dir.string(),
                                    (root / "images.ttex").string()));
        fs::rename(root / "tensor.pack", dir / "tensor.pack");
        images.push_back(r.seconds);
        images_rss.push_back(r.peak_mb);
    }
    std::printf("btf fit from the packed store: median %.2f s, peak RSS %.0f MB\n", median(packed),
                median(packed_rss));
    std::printf("btf fit from the EXR images:   median %.2f s, peak RSS %.0f MB\n", median(images),
                median(images_rss));
    std::printf("numpy HOSVD from data.npy:     median %.2f s, peak RSS %.0f MB\n", median(numpy),
                median(numpy_rss));
    std::printf(
        "whole process: btf fit from the pack is %.2f x faster than numpy from .npy "
        "(from the images: %.2f x)\n",
        median(numpy) / median(packed), median(numpy) / median(images));
    if (!keep) fs::remove_all(root);
}

}  // namespace

int main(int argc, char** argv) {
    const int V = 37, L = 21, size = 256;
    const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
    const size_t block =
        argc > 2 ? size_t(std::max(16, std::atoi(argv[2]))) : DataTensor::kDefaultBlock;
    std::printf("fit_bench: %d views x %d lights x %dx%d RGB, blocks of %zu values, kernels: %s\n",
                V, L, size, size, block, kernel_isa_name(best_kernel_isa()));
    auto t0 = Clock::now();
    DataTensor D = make_tensor(V, L, size, block);
    const double bytes = double(D.stored_floats()) * 4.0;
    std::printf("tensor: %.1f MB (%.1f MB with block padding), generated in %.2f s\n",
                double(V) * L * D.pixels() * 4.0 / 1e6, bytes / 1e6, seconds_since(t0));

    std::vector<double> reads, fits, read_cpu, fit_cpu;
    double sink = 0;
    for (int i = 0; i < repeats; ++i) {
        t0 = Clock::now();
        const double c0 = cpu_seconds();
        sink += D.energy();
        reads.push_back(seconds_since(t0));
        read_cpu.push_back(cpu_seconds() - c0);
    }
    TuckerOptions options;
    options.ranks = TuckerRanks{12, 8, 0};
    FitReport report;
    TuckerModel model;
    std::vector<double> pass[3];
    for (int i = 0; i < repeats; ++i) {
        model = TuckerModel();  // the basis is allocated (page faults included) in every fit
        t0 = Clock::now();
        const double c0 = cpu_seconds();
        model = fit_tucker(D, options, &report);
        fits.push_back(seconds_since(t0));
        fit_cpu.push_back(cpu_seconds() - c0);
        pass[0].push_back(report.seconds_first_mode);
        pass[1].push_back(report.seconds_second_mode);
        pass[2].push_back(report.seconds_basis);
    }
    // Warm: the basis memory of the previous fit reused (as completion's repeated fits do).
    std::vector<double> warm, warm_cpu;
    for (int i = 0; i < repeats; ++i) {
        FloatBuffer previous = std::move(model.basis);
        t0 = Clock::now();
        const double c0 = cpu_seconds();
        model = fit_tucker(D, options, &report, std::move(previous));
        warm.push_back(seconds_since(t0));
        warm_cpu.push_back(cpu_seconds() - c0);
    }
    const double read_s = median(reads), fit_s = median(fits);
    std::printf("read once (parallel sum of squares): median %.1f ms (%.1f GB/s)\n", read_s * 1e3,
                bytes / read_s / 1e9);
    std::printf(
        "fit ST-HOSVD ranks (12,8), fresh memory: median %.1f ms = %.2f x one read (target <= 7)\n",
        fit_s * 1e3, fit_s / read_s);
    std::printf("  CPU time (all threads): read %.1f ms, fit %.1f ms = %.2f x\n",
                median(read_cpu) * 1e3, median(fit_cpu) * 1e3, median(fit_cpu) / median(read_cpu));
    std::printf("warm fit (basis memory reused): median %.1f ms = %.2f x one read; CPU %.2f x\n",
                median(warm) * 1e3, median(warm) / read_s, median(warm_cpu) / median(read_cpu));
    // Useful flops per pass (symmetric Grams counted once per pair), in the order fitted.
    const double P = double(D.pixels());
    const bool light_first = report.order == ModeOrder::LightFirst;
    const int n1 = light_first ? L : V, n2 = light_first ? V : L, r1 = light_first ? 8 : 12;
    const double flop[3] = {double(n1) * (n1 + 1) / 2 * n2 * P * 2,
                            (double(r1) * n1 * n2 + double(n2) * (n2 + 1) / 2 * r1) * P * 2,
                            (8.0 * L * V + 12.0 * V * 8) * P * 2};
    const std::string names[3] = {
        fmt::format("{} Gram", light_first ? "light" : "view"),
        fmt::format("{} projection + {} Gram", light_first ? "light" : "view",
                    light_first ? "view" : "light"),
        "light + view projection (basis)"};
    std::printf("  order %s; multiply-adds per value: light first %.0f, view first %.0f\n",
                light_first ? "lights first" : "views first",
                st_hosvd_cost(V, L, 12, 8, ModeOrder::LightFirst),
                st_hosvd_cost(V, L, 12, 8, ModeOrder::ViewFirst));
    for (int k = 0; k < 3; ++k)
        std::printf("  pass %d, %s: median %.1f ms, %.0f GFLOP/s\n", k + 1, names[k].c_str(),
                    median(pass[k]) * 1e3, flop[k] / median(pass[k]) / 1e9);
    std::printf("  residual ||D-D^||^2/||D||^2 = %.4e\n",
                report.residual_energy / report.data_energy);

    // Synthesis at random directions over the sampled cap: interpolation + contraction, at
    // ranks (12, 8) and at full ranks, where it is measured against one read of the basis.
    const Sampling sampling = load_sampling("tensortextures-777");
    const auto synthesis_ms = [&](TuckerModel& fitted) {
        TensorTexture tt;
        tt.width = tt.height = size;
        tt.channels = 3;
        tt.channel_layout = "RGB";
        for (const SampleDirection& s : sampling.views) tt.views.push_back(s.direction);
        for (const SampleDirection& s : sampling.lights) tt.lights.push_back(s.direction);
        tt.tucker = std::move(fitted);
        const Synthesizer synth(tt);
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> theta(0, 75), phi(0, 360);
        std::vector<float> out(tt.pixels());
        std::vector<double> frames;
        for (int i = 0; i < 100; ++i) {
            const Direction v = Direction::from_spherical(Degrees(theta(rng)), Degrees(phi(rng)));
            const Direction l = Direction::from_spherical(Degrees(theta(rng)), Degrees(phi(rng)));
            t0 = Clock::now();
            synth.render(v, l, out.data());
            frames.push_back(seconds_since(t0));
        }
        fitted = std::move(tt.tucker);
        return median(frames) * 1e3;
    };
    {
        const double ms = synthesis_ms(model);
        const double basis_mb = double(model.basis.size()) * 4.0 / 1e6;
        std::printf(
            "synthesis 256^2 RGB at ranks (12,8), random directions: median %.2f ms/frame "
            "(target <= 3; basis %.1f MB read once = %.1f GB/s)\n",
            ms, basis_mb, basis_mb / ms);
    }
    {
        TuckerOptions full;
        full.ranks = TuckerRanks{V, L, 0};
        TuckerModel whole = fit_tucker(D, full);
        std::vector<double> basis_reads;
        for (int i = 0; i < repeats; ++i) {
            t0 = Clock::now();
            sink += tbb::parallel_reduce(
                tbb::blocked_range<size_t>(0, whole.basis.size(), size_t(1) << 16), 0.0,
                [&](const tbb::blocked_range<size_t>& r, double a) {
                    return a + sum_squares(whole.basis.data() + r.begin(), r.size());
                },
                [](double a, double b) { return a + b; });
            basis_reads.push_back(seconds_since(t0));
        }
        const double ms = synthesis_ms(whole), read_ms = median(basis_reads) * 1e3;
        std::printf(
            "synthesis at full ranks (%d,%d): median %.2f ms/frame; one read of the %.0f MB "
            "basis %.2f ms; ratio %.2f (bound: 1)\n",
            V, L, ms, double(whole.basis.size()) * 4.0 / 1e6, read_ms, ms / read_ms);
    }

    // numpy baseline on the same data.
    const std::filesystem::path raw =
        std::filesystem::temp_directory_path() / fmt::format("btf_fit_bench_{}.f32", ::getpid());
    {
        std::ofstream f(raw, std::ios::binary);
        std::vector<float> image(D.pixels());
        for (int v = 0; v < V; ++v)
            for (int l = 0; l < L; ++l) {
                D.get_image(v, l, image.data());
                f.write(reinterpret_cast<const char*>(image.data()),
                        std::streamsize(image.size() * 4));
            }
    }
    const std::string script = std::string(BTF_SOURCE_DIR) + "/bench/fit_hosvd_numpy.py";
    const std::string cmd = fmt::format("/usr/bin/python3 {} {} {} {} {} 12 8 3", script,
                                        raw.string(), V, L, D.pixels());
    std::vector<double> numpy;
    if (FILE* p = ::popen(cmd.c_str(), "r")) {
        char line[256];
        while (std::fgets(line, sizeof line, p)) {
            double s, rel;
            if (std::strncmp(line, "numpy_blas ", 11) == 0)
                std::printf("  numpy BLAS: %s", line + 11);
            if (std::sscanf(line, "numpy_fit_s %lf residual_rel %lf", &s, &rel) == 2) {
                numpy.push_back(s);
                std::printf("  numpy run: %.3f s, residual %.4e\n", s, rel);
            }
        }
        ::pclose(p);
    }
    std::filesystem::remove(raw);
    if (numpy.empty()) {
        std::printf("numpy baseline: not available (/usr/bin/python3 with numpy)\n");
    } else {
        std::printf("numpy ST-HOSVD same ranks: median %.1f ms; btfkit is %.1f x faster\n",
                    median(numpy) * 1e3, median(numpy) / fit_s);
    }
    if (!(argc > 3 && std::string(argv[3]) == "--no-process"))
        process_comparison(D, std::min(repeats, 3));
    return sink == 0 ? 1 : 0;
}
