// btf fit: learn a TensorTexture model from a dataset folder.
#include <fmt/format.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <optional>

#include "cli/byte_size.h"
#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "dataset/dataset.h"
#include "dataset/image_check.h"
#include "fitting/cross_validation.h"
#include "fitting/dataset_tensor.h"
#include "fitting/packed_fit.h"
#ifdef BTF_HAVE_MPI
#include "fitting/mpi_fit.h"
#endif
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct FitOptions {
    std::string dataset, output, ranks;
    double energy = 0.999;
    int hooi = 0, max_iterations = 100;
    double tolerance = 1e-4;
    std::string storage = "half";
    std::string memory;
    bool no_verify = false;
    std::string completion = "held-out";
    // --ranks auto: the cross-validation's settings.
    double auto_margin = 0.25;
    bool whole_basis = false;
    int folds = 4, folds_run = 1, texel_step = 0;
    std::string ranks_grid;
};

// --ranks auto: cross-validates the candidate ranks on the loaded tensor, prints the table
// and the choice, and returns the smallest storage within the margin of the best.
TuckerRanks choose_ranks_by_cross_validation(const FitOptions& o, const DatasetTensor& data,
                                             const TuckerOptions& base, bool quiet) {
    CrossValidationOptions co;
    if (!o.ranks_grid.empty())
        co.candidates = parse_rank_grid("--ranks-grid", o.ranks_grid);
    else if (o.whole_basis)
        co.candidates = default_rank_grid(data.tensor.views(), data.tensor.lights());
    else
        co.candidates = default_candidates(data.tensor);
    for_option("--ranks-grid", [&] {
        for (const TuckerRanks& r : co.candidates)
            check_ranks(r, data.tensor.views(), data.tensor.lights());
    });
    co.every = o.folds;
    co.folds = o.folds_run;
    co.texel_step = o.texel_step;
    co.fit.hooi_sweeps = base.hooi_sweeps;
    co.fit.cancel = base.cancel;
    if (!quiet)
        co.on_candidate = [&](size_t i, size_t n) {
            fmt::print(stderr, "cross-validation: ranks {} scored ({} of {})\n",
                       rank_text(co.candidates[i]), i + 1, n);
        };
    const CrossValidation cv = for_option(
        "--folds", [&] { return cross_validate(data.tensor, data.views, data.lights, co); });
    const size_t chosen = choose_by_margin(cv, o.auto_margin);
    double best = cv.rows[0].spacing_corrected_psnr_db;
    for (const CrossValidationRow& r : cv.rows) best = std::max(best, r.spacing_corrected_psnr_db);
    fmt::print("{}", format_cross_validation(cv, chosen));
    const CrossValidationRow& c = cv.rows[chosen];
    fmt::print(
        "--ranks auto: {}, the smallest storage within {:.2f} dB of the best held-out "
        "PSNR at the full sampling's spacing ({:.2f} dB against {:.2f} dB)\n",
        rank_text(c.ranks), o.auto_margin, c.spacing_corrected_psnr_db, best);
    return c.ranks;
}

// The dataset's tensor fitted: from DIR/tensor.pack when there is a current one (streamed
// when it exceeds the budget), else from the images, in memory.
TensorTexture fit_dataset(const Dataset& dataset, const TuckerOptions& options, size_t budget,
                          bool quiet) {
    std::vector<Direction> views, lights;
    for (const SampleDirection& s : dataset.sampling.views) views.push_back(s.direction);
    for (const SampleDirection& s : dataset.sampling.lights) lights.push_back(s.direction);
    const size_t need = in_memory_tensor_bytes(
        int(views.size()), int(lights.size()),
        size_t(dataset.width) * size_t(dataset.height) * size_t(dataset.channels),
        DataTensor::kDefaultBlock);
    std::unique_ptr<PackedTensor> pack;
    try {
        pack = open_current_pack(dataset);
    } catch (const InputError& e) {
        if (need > budget) throw;
        if (!quiet) fmt::print(stderr, "note: {}; reading the images instead\n", e.what());
    }
    if (pack) {
        PackedFitOptions fo;
        fo.memory = budget;
        fo.quiet = quiet;
        PackedFitReport report;
        TensorTexture model = fit_packed(*pack, views, lights, options, fo, &report);
        if (!quiet && report.streamed)
            fmt::print(stderr,
                       "streamed {} in {} passes of {} slabs ({} blocks each) within --memory "
                       "{}; {:.2f} s waiting for reads\n",
                       pack->file().string(), report.passes, report.slabs, report.slab_blocks,
                       byte_size_text(double(budget)), report.read_wait_seconds);
        return model;
    }
    if (need > budget)
        throw InputError("--memory",
                         fmt::format("the tensor needs {} in memory, more than the budget of {}: "
                                     "pack the dataset first (btf dataset pack {}) and the fit "
                                     "streams it",
                                     byte_size_text(double(need)), byte_size_text(double(budget)),
                                     dataset.dir.string()));
    DatasetTensor data = load_dataset_tensor(dataset, quiet);
    return fit_tensor_texture(data.tensor, std::move(data.views), std::move(data.lights), options);
}

void run_fit(const FitOptions& o, const GlobalOptions& g) {
    TuckerOptions options;
    const bool auto_ranks = o.ranks == "auto";
    if (!o.ranks.empty() && !auto_ranks) options.ranks = parse_ranks("--ranks", o.ranks);
    if (!auto_ranks && !o.ranks_grid.empty())
        throw InputError("--ranks-grid", "needs --ranks auto");
    check_range("--auto-margin", o.auto_margin, {0}, {100});
    if (o.folds < 2) throw InputError("--folds", fmt::format("{} is below 2", o.folds));
    if (o.folds_run < 0)
        throw InputError("--folds-run", fmt::format("{} is negative", o.folds_run));
    if (o.texel_step < 0)
        throw InputError("--texel-step", fmt::format("{} is negative", o.texel_step));
    options.energy = check_range("--energy", o.energy, {0, true}, {1});
    const size_t budget =
        o.memory.empty() ? default_memory_budget() : parse_byte_size("--memory", o.memory);
    const Dataset dataset = read_dataset(o.dataset);
    // From a current pack: its blocks are checked against their checksums as they are read
    // (the images were checked when it was packed); otherwise the images, here.
    if (o.no_verify)
        fmt::print(stderr, "btf fit: image checksums not checked (--no-verify)\n");
    else if (!open_current_pack(dataset))
        require_intact_images(dataset, g.quiet, "--no-verify");
    if (options.ranks)
        for_option("--ranks", [&] {
            check_ranks(*options.ranks, int(dataset.sampling.views.size()),
                        int(dataset.sampling.lights.size()));
        });
    options.hooi_sweeps = o.hooi;
    options.completion_tolerance = o.tolerance;
    options.completion_max_iterations = o.max_iterations;
    options.completion =
        o.completion == "alternating" ? CompletionMethod::Alternating : CompletionMethod::HeldOut;
    if (!g.quiet)
        options.on_completion_step = [&](int fits, double change) {
            fmt::print(stderr, "completion: fit {}, filled samples changed by {:.2e}\n", fits,
                       change);
        };
    const auto t0 = std::chrono::steady_clock::now();
    // --ranks auto: the tensor in memory once, for the cross-validation and the fit.
    std::optional<DatasetTensor> loaded;
    if (auto_ranks) {
        const size_t need = in_memory_tensor_bytes(
            int(dataset.sampling.views.size()), int(dataset.sampling.lights.size()),
            size_t(dataset.width) * size_t(dataset.height) * size_t(dataset.channels),
            DataTensor::kDefaultBlock);
        if (need > budget)
            throw InputError("--ranks", fmt::format("auto cross-validates in memory: the tensor "
                                                    "needs {}, more than --memory {}",
                                                    byte_size_text(double(need)),
                                                    byte_size_text(double(budget))));
        loaded = load_dataset_tensor(dataset, g.quiet);
        options.ranks = choose_ranks_by_cross_validation(o, *loaded, options, g.quiet);
    }
    auto fit_here = [&] {
        if (!loaded) return fit_dataset(dataset, options, budget, g.quiet);
        return fit_tensor_texture(loaded->tensor, std::move(loaded->views),
                                  std::move(loaded->lights), options);
    };
#ifdef BTF_HAVE_MPI
    // Under mpirun: the ranks share the packed store; rank 0 writes the model and reports.
    std::optional<MpiSession> mpi;
    if (launched_by_mpi()) mpi.emplace();
    const bool lead = !mpi || mpi->rank() == 0;
    const TensorTexture model = [&] {
        if (!mpi) return fit_here();
        if (auto_ranks)
            throw InputError("--ranks",
                             "auto is not available under MPI: cross-validate with "
                             "btf eval --cross-validate and pass the ranks");
        const std::unique_ptr<PackedTensor> pack = open_current_pack(dataset);
        if (!pack)
            throw InputError(o.dataset, fmt::format("a distributed fit reads the packed store: "
                                                    "run `btf dataset pack {}` first",
                                                    o.dataset));
        std::vector<Direction> views, lights;
        for (const SampleDirection& s : dataset.sampling.views) views.push_back(s.direction);
        for (const SampleDirection& s : dataset.sampling.lights) lights.push_back(s.direction);
        PackedFitOptions fo;
        fo.memory = budget;
        fo.quiet = g.quiet;
        MpiFitReport report;
        TuckerOptions shared = options;
        if (!lead) shared.on_completion_step = nullptr;
        try {
            TensorTexture m = fit_packed_mpi(*mpi, *pack, views, lights, shared, fo, &report);
            if (!g.quiet)
                fmt::print(stderr,
                           "rank {} of {}: blocks [{}, {}), {} passes, allreduce {:.3f} s, "
                           "gather {:.3f} s, waiting for reads {:.2f} s\n",
                           mpi->rank(), mpi->size(), report.blocks_begin, report.blocks_end,
                           report.passes, report.allreduce_seconds, report.gather_seconds,
                           report.read_wait_seconds);
            return m;
        } catch (const Error& e) {
            // The other ranks would wait in a collective for this one: end them all.
            fmt::print(stderr, "btf: error: rank {}: {}\n", mpi->rank(), e.what());
            mpi->abort(e.exit_code());
        }
    }();
    if (!lead) return;
#else
    const TensorTexture model = fit_here();
#endif
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // Temporaries a killed fit left beside its model (only btfkit's, only of dead writers).
    const std::filesystem::path out_dir = std::filesystem::path(o.output).parent_path();
    remove_stale_temporaries(out_dir.empty() ? std::filesystem::path(".") : out_dir);
    const TtexStorage storage =
        write_ttex(o.output, model, o.storage == "float" ? TtexStorage::Float : TtexStorage::Half);
    const FitStatistics& s = model.stats;
    const TuckerModel& t = model.tucker;
    fmt::print("fitted {} views x {} lights of {}x{}x{} in {:.2f} s: ranks ({}, {}{})\n",
               model.views.size(), model.lights.size(), model.width, model.height, model.channels,
               seconds, t.view_rank(), t.light_rank(),
               t.pixel_truncated() ? fmt::format(", {}", t.pixel_rank()) : "");
    // Held-out completion reports over the measured samples; the alternating fill (asked for)
    // over the tensor as filled.
    const bool alternated = s.missing > 0 && s.completion_fill.empty();
    fmt::print("over the {} {}: relative error {:.3e}, RMSE {:.4g}, PSNR {:.2f} dB (peak {:.4g})\n",
               model.views.size() * model.lights.size() - (alternated ? 0 : s.missing),
               alternated ? "samples as filled (measured and completed)" : "measured samples",
               s.data_energy > 0 ? std::sqrt(s.residual_energy / s.data_energy) : 0.0, s.rmse,
               s.psnr_db, s.peak);
    if (alternated) {
        fmt::print(
            "completed {} missing samples in {} fits by alternating fit and refill (last "
            "change {:.2e}); their error is not estimated\n",
            s.missing, s.completion_iterations, s.completion_change);
    } else if (s.missing > 0) {
        // In memory a held-out choice runs completion fits; out of core it chooses none.
        if (s.completion_iterations == 0 && s.completion_held_out > 0)
            fmt::print(stderr,
                       "note: out of core and under MPI the fill is chosen between the pixel "
                       "mean and the neighbours' interpolation; the completion candidates need "
                       "the tensor in memory (raise --memory)\n");
        fmt::print(
            "filled {} missing samples ({}; {} completion fits tried); estimated relative error "
            "of the model there {:.3f}, from {} measured samples held out\n",
            s.missing, s.completion_fill, s.completion_iterations, s.completion_change,
            s.completion_held_out);
    }
    if (o.storage == "half" && storage == TtexStorage::Float)
        fmt::print(stderr, "note: basis values beyond half float's range: stored as float\n");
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
        "wrote {} ({} basis, {} bytes = {:.1f} MB; the dataset's images: {} bytes = {:.1f} MB, "
        "{:.2f}x "
        "the model; {:.1f}x fewer values)\n",
        o.output, ttex_storage_name(storage), uintmax_t(model_bytes), model_bytes / 1e6,
        dataset_bytes, double(dataset_bytes) / 1e6, double(dataset_bytes) / model_bytes,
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
                                  "View,light[,pixel] ranks (default: chosen by --energy), or "
                                  "auto: cross-validate candidate ranks (every --folds-th "
                                  "sample of each ring held out) and take the smallest storage "
                                  "within --auto-margin dB of the best held-out PSNR taken to "
                                  "the full sampling's spacing (a held-out sample sits in a gap "
                                  "twice as wide; the error beyond the fit's own is halved)");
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
    cmd->add_option("--memory", o->memory,
                    "Memory budget for the data tensor, e.g. 4G or 512M (default: half the "
                    "machine's memory). A tensor larger than it is streamed from the dataset's "
                    "packed store (btf dataset pack) pass by pass");
    cmd->add_option("--storage", o->storage,
                    "How the model file stores the basis images: half (16-bit float, half the "
                    "size, relative error <= 2^-11) or float")
        ->capture_default_str()
        ->check(CLI::IsMember({"half", "float"}));
    cmd->add_option(
           "--completion", o->completion,
           "How missing samples are filled: held-out (the fill whose model best "
           "predicts some measured samples hidden from it; in memory) or alternating "
           "(fit and refill until the fill settles; statistics then cover the filled tensor)")
        ->capture_default_str()
        ->check(CLI::IsMember({"held-out", "alternating"}));
    cmd->add_option("--auto-margin", o->auto_margin,
                    "With --ranks auto: the held-out PSNR margin (dB) within which the "
                    "smallest model is taken")
        ->capture_default_str();
    cmd->add_flag("--whole-basis", o->whole_basis,
                  "With --ranks auto and the default grid: only candidates that store the "
                  "whole basis (by default the full view and light ranks with the pixel mode "
                  "truncated to 16, 32, 64, ... images are candidates too)");
    cmd->add_option("--folds", o->folds,
                    "With --ranks auto: K (every K-th sample of each ring held out)")
        ->capture_default_str();
    cmd->add_option("--folds-run", o->folds_run,
                    "With --ranks auto: folds run (offsets 0, 1, ...; 0: all K)")
        ->capture_default_str();
    cmd->add_option("--texel-step", o->texel_step,
                    "With --ranks auto: cross-validate on every S-th texel in x and y (0: the "
                    "smallest step leaving at most 64 texels a side)")
        ->capture_default_str();
    cmd->add_option("--ranks-grid", o->ranks_grid,
                    "With --ranks auto: candidate ranks \"V,L V,L,P ...\" (P: pixel rank; "
                    "default: rank pairs from about a quarter of each mode to all of it in five "
                    "steps, and the full ranks with the pixel mode truncated to 16, 32, 64, ... "
                    "images while that halves the storage)");
    cmd->add_flag("--no-verify", o->no_verify,
                  "Use the images without checking their checksums against the manifest");
    cmd->callback([o, &g] { run_fit(*o, g); });
}

}  // namespace btf::cli
