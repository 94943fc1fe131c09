// `btf plan`: plan a capture schedule for a rig and a sampling, write schedule.yaml and
// optionally a plot, and print the summary.
#include <fmt/format.h>

#include <optional>

#include "cli/commands.h"
#include "cli/option_values.h"
#include "core/error.h"
#include "rig/plan_plot.h"
#include "rig/schedule.h"

namespace btf::cli {

namespace {

struct PlanCommandOptions {
    std::string rig = "arm4";
    std::string sampling = "tensortextures-777";
    std::string order = "optimized";
    std::string output;
    std::string plot;
    uint64_t seed = kDefaultSeed;
};

void run_plan(const PlanCommandOptions& o, const GlobalOptions& g) {
    PlanOptions options;
    options.order = parse_plan_order(o.order, "--order");
    options.seed = o.seed;
    if (!o.plot.empty() && !drawing_extension_supported(o.plot))
        throw InputError("--plot", fmt::format("'{}' must end in .svg or .png", o.plot));
    RigModel rig = load_rig(o.rig);
    Sampling sampling = load_sampling(o.sampling);
    if (!g.quiet) fmt::print(stderr, "planning {} pairs...\n", sampling.pair_count());
    Schedule schedule = plan_schedule(rig, sampling, options);
    std::optional<double> naive_total;
    if (options.order == PlanOrder::Naive) {
        naive_total = schedule.total_s;
    } else {
        PlanOptions naive = options;
        naive.order = PlanOrder::Naive;
        naive_total = plan_schedule(rig, sampling, naive).total_s;
    }
    write_schedule(o.output, schedule);
    if (!o.plot.empty()) write_plan_plot(o.plot, schedule, naive_total);
    fmt::print("{}", schedule_summary(schedule, naive_total));
    fmt::print("  wrote {}{}\n", o.output, o.plot.empty() ? "" : ", " + o.plot);
}

}  // namespace

void setup_plan(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<PlanCommandOptions>();
    CLI::App* cmd = app.add_subcommand(
        "plan",
        "Plan the order in which the rig captures every (view, light) pair of a sampling, "
        "minimising the total capture time; write a self-contained schedule.yaml");
    cmd->add_option("--rig", o->rig,
                    "Rig model: the built-in 'arm4' or a rig YAML file (axes, limits, rates, "
                    "controllers)")
        ->capture_default_str();
    cmd->add_option("--sampling", o->sampling,
                    "Sampling: a preset (tensortextures-777, bonn-81) or a YAML ring-list file")
        ->capture_default_str();
    cmd->add_option("--order", o->order,
                    "optimized: minimise the total move time; naive: views by id, then lights by "
                    "id (for comparison)")
        ->capture_default_str();
    cmd->add_option("-o,--out,--output", o->output, "Where to write the schedule (schedule.yaml)")
        ->required();
    cmd->add_option("--plot", o->plot,
                    "Also draw the samples and the rig's path on the hemisphere to this .svg or "
                    ".png file");
    cmd->add_option("--seed", o->seed, "Seed of the optimizer's perturbations (deterministic)")
        ->capture_default_str();
    cmd->callback([o, &g] { run_plan(*o, g); });
}

}  // namespace btf::cli
