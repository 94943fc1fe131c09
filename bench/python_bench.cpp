// python_bench: the btfkit Python module's fit and synthesize against the C++ calls they
// make, in one process on the same files. The interpreter is embedded and imports btfkit
// from build/python; each Python call is timed in Python (perf_counter) beside the C++ call
// on its own copy of the same data, alternating, so that a loaded host slows both alike.
// The data: the 777-pair tensortextures-777 set of the coins surface at 256² RGB (611 MB as
// float32), captured with `btf capture --no-rig` into build/bench/ on the first run.
// Prints medians and the ratios Python / C++ (target: within 5 %):
//   - fit at ranks (12, 8): btfkit.fit(dataset) against fit_tensor_texture on the tensor laid
//     out as btfkit.Dataset loads it (one image row per block) and as `btf fit` does;
//   - btfkit.fit of a plain numpy copy with views= and lights= (one copy into the layout);
//   - synthesis at 300 random directions: model.synthesize against Synthesizer::render, into
//     one buffer written again and again (out=) and into a new one per image.
//
//   bench_python [repeats] [size]
#include <fmt/format.h>
#include <pybind11/embed.h>
#include <pybind11/stl.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <random>
#include <vector>

#include "bench/bench_timing.h"
#include "dataset/dataset.h"
#include "fitting/dataset_tensor.h"
#include "fitting/synthesis.h"
#include "fitting/tensor_texture.h"
#include "fitting/ttex.h"

namespace py = pybind11;
namespace fs = std::filesystem;
using namespace btf;
using btf::bench::Clock;
using btf::bench::cpu_seconds;
using btf::bench::median;
using btf::bench::seconds_since;

namespace {

// Wall and process CPU seconds (all threads) of calls: on a loaded host the CPU time is the
// steadier figure, and pairs of calls made back to back give the steadiest ratio.
struct Times {
    std::vector<double> wall, cpu;
    template <class F>
    void time(F&& f) {
        const auto t0 = Clock::now();
        const double c0 = cpu_seconds();
        f();
        cpu.push_back(cpu_seconds() - c0);
        wall.push_back(seconds_since(t0));
    }
};

double median_ratio(const std::vector<double>& a, const std::vector<double>& b) {
    std::vector<double> r;
    for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) r.push_back(a[i] / b[i]);
    return median(r);
}

fs::path dataset_folder(int size) {
    const fs::path dir = fs::path(BTF_BENCH_DIR) / fmt::format("python-bench-coins-{}", size);
    if (!fs::exists(dir / "dataset.yaml")) {
        std::printf("capturing tensortextures-777 at %d^2 into %s ...\n", size, dir.c_str());
        std::fflush(stdout);
        const std::string cmd = fmt::format(
            "'{}' capture --no-rig -q --sampling tensortextures-777 --size {} --spp 1 --out '{}'",
            BTF_EXE, size, dir.string());
        if (std::system(cmd.c_str()) != 0) throw Error("bench_python: the capture failed");
    }
    return dir;
}

std::string per_run(const std::vector<double>& v, double scale) {
    std::string s;
    for (double x : v) s += fmt::format("{}{:.0f}", s.empty() ? "" : " ", x * scale);
    return s;
}

void print_pair(const char* what, const Times& py, const Times& cpp, const char* unit,
                double scale) {
    std::printf(
        "  %s: Python median %.3f %s vs C++ %.3f %s: wall %.3f x (median of pairs "
        "%.3f x), CPU %.3f x (pairs %.3f x)\n",
        what, median(py.wall) * scale, unit, median(cpp.wall) * scale, unit,
        median(py.wall) / median(cpp.wall), median_ratio(py.wall, cpp.wall),
        median(py.cpu) / median(cpp.cpu), median_ratio(py.cpu, cpp.cpu));
}

// Synthesis: one model file, loaded by each side; each direction by both, in turns.
void bench_synthesis(const py::module_& np, const py::module_& btfkit, const py::object& ds,
                     const py::tuple& ranks) {
    const fs::path model_file =
        fs::temp_directory_path() / fmt::format("bench_python_{}.ttex", ::getpid());
    btfkit.attr("fit")(ds, ranks).attr("save")(model_file.string());
    const TensorTexture model = read_ttex(model_file);
    const Synthesizer synth(model);
    const py::object synthesize =
        btfkit.attr("Model").attr("load")(model_file.string()).attr("synthesize");
    fs::remove(model_file);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> theta(0, 75), phi(0, 360);
    // Into one buffer written again and again (C++ render(view, light, out), Python out=),
    // and into a new buffer per image (a new numpy array; a new float[] in C++).
    std::vector<float> out(model.pixels());
    const py::object py_out =
        np.attr("empty")(py::make_tuple(model.height, model.width, model.channels), "float32");
    Times cpp_reused, py_reused, cpp_fresh, py_fresh;
    constexpr int kFrames = 300;
    for (int i = 0; i < kFrames; ++i) {
        const double vt = theta(rng), vp = phi(rng), lt = theta(rng), lp = phi(rng);
        const py::tuple v = py::make_tuple(vt, vp), l = py::make_tuple(lt, lp);
        const Direction vd = Direction::from_spherical(Degrees(vt), Degrees(vp));
        const Direction ld = Direction::from_spherical(Degrees(lt), Degrees(lp));
        for (int k = 0; k < 4; ++k) switch ((i + k) % 4) {
                case 0:
                    cpp_reused.time([&] { synth.render(vd, ld, out.data()); });
                    break;
                case 1:
                    py_reused.time([&] { synthesize(v, l, py::arg("out") = py_out); });
                    break;
                case 2:
                    cpp_fresh.time([&] {
                        std::unique_ptr<float[]> image(new float[model.pixels()]);
                        synth.render(vd, ld, image.get());
                    });
                    break;
                default:
                    py_fresh.time([&] { synthesize(v, l); });
            }
    }
    std::printf(
        "synthesis %dx%d RGB at ranks (12, 8), %d random directions, C++ "
        "Synthesizer::render against Python model.synthesize; target <= 1.05 x:\n",
        model.width, model.height, kFrames);
    print_pair("into one buffer (out=)", py_reused, cpp_reused, "ms", 1e3);
    print_pair("into a new buffer each", py_fresh, cpp_fresh, "ms", 1e3);
}

// Fits: each repeat one of each, in rotating order; then btfkit.fit of a numpy copy.
void bench_fits(const Dataset& dataset, const py::module_& np, const py::module_& btfkit,
                const py::object& ds, const py::tuple& ranks, int repeats) {
    DatasetTensorOptions row_layout;
    row_layout.quiet = true;
    row_layout.row_blocks = true;
    const DatasetTensor rows = load_dataset_tensor(dataset, row_layout);
    const DatasetTensor blocks = load_dataset_tensor(dataset, true);
    TuckerOptions options;
    options.ranks = TuckerRanks{ranks[0].cast<int>(), ranks[1].cast<int>(), 0};
    const py::object fit = btfkit.attr("fit");
    Times fit_rows, fit_blocks, fit_py;
    for (int i = 0; i < repeats; ++i)
        for (int k = 0; k < 3; ++k) switch ((i + k) % 3) {
                case 0:
                    fit_rows.time(
                        [&] { fit_tensor_texture(rows.tensor, rows.views, rows.lights, options); });
                    break;
                case 1:
                    fit_blocks.time([&] {
                        fit_tensor_texture(blocks.tensor, blocks.views, blocks.lights, options);
                    });
                    break;
                default:
                    fit_py.time([&] { fit(ds, ranks); });
            }
    Times fit_numpy;
    {
        const py::object tensor = np.attr("ascontiguousarray")(ds.attr("data"));
        const py::object views = ds.attr("views"), lights = ds.attr("lights");
        for (int i = 0; i < std::max(1, repeats / 2); ++i)
            fit_numpy.time(
                [&] { fit(tensor, ranks, py::arg("views") = views, py::arg("lights") = lights); });
    }
    std::printf(
        "fit, C++ fit_tensor_texture on the row-blocked tensor (btfkit.Dataset's layout): "
        "median %.1f ms (runs: %s)\n",
        median(fit_rows.wall) * 1e3, per_run(fit_rows.wall, 1e3).c_str());
    std::printf(
        "fit, C++ fit_tensor_texture on the default blocks (btf fit's layout): median "
        "%.1f ms (runs: %s)\n",
        median(fit_blocks.wall) * 1e3, per_run(fit_blocks.wall, 1e3).c_str());
    std::printf("fit, Python btfkit.fit(dataset): median %.1f ms (runs: %s); target <= 1.05 x:\n",
                median(fit_py.wall) * 1e3, per_run(fit_py.wall, 1e3).c_str());
    print_pair("against the C++ call on the same tensor", fit_py, fit_rows, "ms", 1e3);
    print_pair("against btf fit's layout", fit_py, fit_blocks, "ms", 1e3);
    std::printf(
        "fit, Python btfkit.fit(numpy copy, views=, lights=): median %.1f ms = %.3f x btf "
        "fit's layout (it copies the tensor once into the fit's layout and checks it is "
        "finite)\n",
        median(fit_numpy.wall) * 1e3, median(fit_numpy.wall) / median(fit_blocks.wall));
}

}  // namespace

int main(int argc, char** argv) {
    const int repeats = argc > 1 ? std::max(1, std::atoi(argv[1])) : 7;
    const int size = argc > 2 ? std::max(16, std::atoi(argv[2])) : 256;
    const fs::path dir = dataset_folder(size);
    const Dataset dataset = read_dataset(dir);

    py::scoped_interpreter interpreter;
    py::module_::import("sys").attr("path").attr("insert")(0, BTF_PYTHON_MODULE_DIR);
    const py::module_ np = py::module_::import("numpy");
    const py::module_ btfkit = py::module_::import("btfkit");
    const py::object ds = btfkit.attr("Dataset")(dir.string()).attr("load")();
    const py::tuple ranks = py::make_tuple(12, 8);
    std::printf("bench_python: %s (%.0f MB as float32); ranks (12, 8), %d repeats\n",
                std::string(py::repr(ds)).c_str(),
                double(ds.attr("data").attr("nbytes").cast<size_t>()) / 1e6, repeats);
    bench_synthesis(np, btfkit, ds, ranks);
    bench_fits(dataset, np, btfkit, ds, ranks, repeats);
    return 0;
}
