// btf eval: score a TensorTexture model on a dataset, with baselines in the same table; or
// (--cross-validate) score rank pairs on samples held out of the dataset itself.
#include <fmt/format.h>

#include <filesystem>
#include <memory>
#include <optional>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/atomic_file.h"
#include "dataset/dataset.h"
#include "fitting/cross_validation.h"
#include "fitting/dataset_tensor.h"
#include "fitting/evaluation.h"
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct EvalOptions {
    std::string model, dataset, train, csv, interpolation = "auto";
    bool per_sample = false;
    bool cross_validate = false;
    int folds = 4, folds_run = 0, texel_step = 0;
    std::string ranks_grid;
};

void run_cross_validation(const EvalOptions& o, const GlobalOptions& g) {
    CrossValidationOptions co;
    if (!o.ranks_grid.empty()) co.candidates = parse_rank_grid("--ranks-grid", o.ranks_grid);
    if (o.folds < 2)
        throw InputError("--folds", fmt::format("{} is below 2 (every K-th sample of each ring "
                                                "is held out)",
                                                o.folds));
    if (o.folds_run < 0)
        throw InputError("--folds-run", fmt::format("{} is negative", o.folds_run));
    if (o.texel_step < 0)
        throw InputError("--texel-step", fmt::format("{} is negative", o.texel_step));
    co.every = o.folds;
    co.folds = o.folds_run;
    co.texel_step = o.texel_step;
    co.interpolation = parse_interpolation_scheme(o.interpolation, "--interpolation");
    const Dataset dataset = read_dataset(o.dataset);
    const DatasetTensor data = load_dataset_tensor(dataset, g.quiet);
    if (co.candidates.empty()) co.candidates = default_candidates(data.tensor);
    for_option("--ranks-grid", [&] {
        for (const TuckerRanks& r : co.candidates)
            check_ranks(r, data.tensor.views(), data.tensor.lights());
    });
    if (!g.quiet)
        co.on_candidate = [&](size_t i, size_t n) {
            fmt::print(stderr, "cross-validation: ranks {} scored ({} of {})\n",
                       rank_text(co.candidates[i]), i + 1, n);
        };
    const CrossValidation cv = for_option(
        "--folds", [&] { return cross_validate(data.tensor, data.views, data.lights, co); });
    fmt::print("{}", format_cross_validation(cv, cv.rows.size()));
    uintmax_t bytes = 0;
    for (const DatasetEntry& e : dataset.entries)
        if (!e.file.empty()) {
            std::error_code ec;
            const uintmax_t n = std::filesystem::file_size(dataset.dir / e.file, ec);
            if (!ec) bytes += n;
        }
    fmt::print("the dataset's images: {} bytes\n", bytes);
}

void run_eval(const EvalOptions& o, const GlobalOptions& g) {
    if (o.cross_validate) return run_cross_validation(o, g);
    if (o.model.empty())
        throw InputError("--model", "is required (or --cross-validate to score rank pairs)");
    const TensorTexture model = read_ttex(o.model);
    const DatasetTensor test = load_dataset_tensor(read_dataset(o.dataset), g.quiet);
    std::optional<DatasetTensor> train;
    const DatasetTensor* baseline = nullptr;
    if (!o.train.empty()) {
        train = load_dataset_tensor(read_dataset(o.train), g.quiet);
        baseline = &*train;
    } else if (same_samples(model, test)) {
        baseline = &test;  // scoring the training samples themselves
        fmt::print(
            "note: the dataset has the model's sample directions; nearest and blend "
            "baselines reproduce it exactly (pass --train for held-out scoring)\n");
    }
    EvaluationOptions eo;
    eo.quiet = g.quiet;
    eo.interpolation = parse_interpolation_scheme(o.interpolation, "--interpolation");
    const Evaluation e = evaluate_model(model, test, baseline, eo);
    fmt::print("{}", format_evaluation(e, o.per_sample));
    if (!o.csv.empty()) {
        write_file_atomically(o.csv, evaluation_csv(e));
        fmt::print("wrote per-sample errors to {}\n", o.csv);
    }
}

}  // namespace

void setup_eval(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<EvalOptions>();
    CLI::App* cmd = app.add_subcommand(
        "eval",
        "Score a model on a dataset: RMSE/PSNR per sample and in summary, with PCA, "
        "nearest-sample and blending baselines; or --cross-validate: held-out PSNR per rank "
        "pair from the dataset alone");
    cmd->add_option("--model", o->model, "Model file (.ttex); not with --cross-validate");
    cmd->add_option("DATASET,--dataset", o->dataset, "Dataset to score (e.g. novel directions)")
        ->required();
    cmd->add_option("--train", o->train,
                    "The dataset the model was fitted on, for the baselines (default: the "
                    "scored dataset when its directions are the model's)");
    cmd->add_flag("--per-sample", o->per_sample, "Print one line per sample");
    cmd->add_option("--csv", o->csv, "Write per-sample errors as CSV");
    cmd->add_option(
           "--interpolation", o->interpolation,
           std::string(btf::kInterpolationHelp) + "; the baselines blend with the same weights")
        ->capture_default_str();
    cmd->add_flag("--cross-validate", o->cross_validate,
                  "Hold out every K-th sample of each ring of the dataset's views and of its "
                  "lights, fit each rank pair on the rest, predict the held-out pairs by "
                  "interpolating the factor rows, and print a table of ranks, .ttex bytes "
                  "(half-float basis) and held-out PSNR, as measured and taken to the full "
                  "sampling's spacing; no model needed");
    cmd->add_option("--folds", o->folds,
                    "With --cross-validate: K (every K-th sample of each ring held out; K "
                    "folds, one per offset)")
        ->capture_default_str();
    cmd->add_option("--folds-run", o->folds_run,
                    "With --cross-validate: run only the first N folds (0: all K)")
        ->capture_default_str();
    cmd->add_option("--texel-step", o->texel_step,
                    "With --cross-validate: fit and score every S-th texel in x and y (0: the "
                    "smallest step leaving at most 64 texels a side)")
        ->capture_default_str();
    cmd->add_option("--ranks-grid", o->ranks_grid,
                    "With --cross-validate: ranks \"V,L V,L,P ...\" (P: pixel rank; default: "
                    "rank pairs from about a quarter of each mode to all of it in five steps, "
                    "and the full ranks with the pixel mode truncated to 16, 32, 64, ... "
                    "images while that halves the storage)");
    cmd->callback([o, &g] { run_eval(*o, g); });
}

}  // namespace btf::cli
