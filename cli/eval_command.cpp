// btf eval: score a TensorTexture model on a dataset, with baselines in the same table.
#include <fmt/format.h>

#include <memory>
#include <optional>

#include "cli/commands.h"
#include "core/atomic_file.h"
#include "dataset/dataset.h"
#include "fitting/evaluation.h"
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct EvalOptions {
    std::string model, dataset, train, csv, interpolation = "auto";
    bool per_sample = false;
};

void run_eval(const EvalOptions& o, const GlobalOptions& g) {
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
        "nearest-sample and blending baselines");
    cmd->add_option("--model", o->model, "Model file (.ttex)")->required();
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
    cmd->callback([o, &g] { run_eval(*o, g); });
}

}  // namespace btf::cli
