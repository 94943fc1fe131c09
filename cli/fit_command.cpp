// btf fit: learn a TensorTexture model from a dataset folder.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/error.h"
#include "dataset/dataset.h"
#include "fitting/dataset_tensor.h"
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct FitOptions {
    std::string dataset, output, ranks;
    double energy = 0.999;
    int hooi = 0, max_iterations = 100;
    double tolerance = 1e-4;
};

void run_fit(const FitOptions& o, const GlobalOptions& g) {
    TuckerOptions options;
    if (!o.ranks.empty()) options.ranks = parse_ranks("--ranks", o.ranks);
    options.energy = check_range("--energy", o.energy, {0, true}, {1});
    const Dataset dataset = read_dataset(o.dataset);
    DatasetTensor data = load_dataset_tensor(dataset, g.quiet);
    if (options.ranks)
        for_option("--ranks",
                   [&] { check_ranks(*options.ranks, data.tensor.views(), data.tensor.lights()); });
    options.hooi_sweeps = o.hooi;
    options.completion_tolerance = o.tolerance;
    options.completion_max_iterations = o.max_iterations;
    if (!g.quiet)
        options.on_completion_step = [&](int fits, double change) {
            fmt::print(stderr, "completion: fit {}, filled samples changed by {:.2e}\n", fits,
                       change);
        };
    const auto t0 = std::chrono::steady_clock::now();
    const TensorTexture model =
        fit_tensor_texture(data.tensor, std::move(data.views), std::move(data.lights), options);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_ttex(o.output, model);
    const FitStatistics& s = model.stats;
    const TuckerModel& t = model.tucker;
    fmt::print("fitted {} views x {} lights of {}x{}x{} in {:.2f} s: ranks ({}, {}{})\n",
               model.views.size(), model.lights.size(), model.width, model.height, model.channels,
               seconds, t.view_rank(), t.light_rank(),
               t.pixel_truncated() ? fmt::format(", {}", t.pixel_rank()) : "");
    fmt::print(
        "over the {} measured samples: relative error {:.3e}, RMSE {:.4g}, PSNR {:.2f} dB "
        "(peak {:.4g})\n",
        model.views.size() * model.lights.size() - s.missing,
        s.data_energy > 0 ? std::sqrt(s.residual_energy / s.data_energy) : 0.0, s.rmse, s.psnr_db,
        s.peak);
    if (s.missing > 0)
        fmt::print(
            "filled {} missing samples ({}; {} completion fits tried); estimated relative error "
            "of the model there {:.3f}, from {} measured samples held out\n",
            s.missing, s.completion_fill, s.completion_iterations, s.completion_change,
            s.completion_held_out);
    // Bytes, not value counts: the model file against the dataset's image files.
    uintmax_t dataset_bytes = 0;
    for (const DatasetEntry& e : dataset.entries)
        if (!e.file.empty()) {
            std::error_code ec;
            const uintmax_t n = std::filesystem::file_size(dataset.dir / e.file, ec);
            if (!ec) dataset_bytes += n;
        }
    const double model_bytes = double(std::filesystem::file_size(o.output));
    fmt::print(
        "wrote {} ({} bytes = {:.1f} MB; the dataset's images: {} bytes = {:.1f} MB, {:.2f}x "
        "the model; {:.1f}x fewer values)\n",
        o.output, uintmax_t(model_bytes), model_bytes / 1e6, dataset_bytes,
        double(dataset_bytes) / 1e6, double(dataset_bytes) / model_bytes,
        double(model.views.size() * model.lights.size() * model.pixels()) /
            double(t.stored_values()));
}

}  // namespace

void setup_fit(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<FitOptions>();
    CLI::App* cmd = app.add_subcommand("fit", "Learn a TensorTexture model from a dataset");
    cmd->add_option("DATASET,--dataset", o->dataset, "Dataset folder")->required();
    cmd->add_option("-o,--out,--output", o->output, "Model file to write (.ttex)")->required();
    auto* ranks = cmd->add_option("--ranks", o->ranks,
                                  "View,light[,pixel] ranks (default: chosen by --energy)");
    cmd->add_option("--energy", o->energy,
                    "Fraction of each mode's energy to keep when choosing ranks")
        ->capture_default_str()
        ->excludes(ranks);
    cmd->add_option("--hooi", o->hooi, "HOOI refinement sweeps after the ST-HOSVD")
        ->capture_default_str()
        ->check(CLI::NonNegativeNumber);
    cmd->add_option("--completion-tolerance", o->tolerance,
                    "Stop filling missing samples when they change by less than this")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--completion-iterations", o->max_iterations,
                    "At most this many fits when filling missing samples (the fill is chosen "
                    "by the error on measured samples held out, stopping early)")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->callback([o, &g] { run_fit(*o, g); });
}

}  // namespace btf::cli
