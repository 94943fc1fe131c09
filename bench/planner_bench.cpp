// Planner benchmark: for the default sampling (and bonn-81) on arm4, prints the lower bound
// on the total move time of any order, the optimized and naive orders' move times, their
// ratios, and the planning time (median of several runs).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <numeric>
#include <string>
#include <vector>

#include "core/clock.h"
#include "rig/planner.h"
#include "rig/schedule.h"

using namespace btf;

namespace {

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void run(const std::string& sampling_name, int runs, int bound_iterations) {
    RigModel rig = load_rig("arm4");
    Sampling sampling = load_sampling(sampling_name);

    PlanOptions optimized_options, naive_options;
    naive_options.order = PlanOrder::Naive;
    std::vector<double> plan_times;
    Schedule optimized;
    for (int r = 0; r < runs; ++r) {
        auto t0 = std::chrono::steady_clock::now();
        optimized = plan_schedule(rig, sampling, optimized_options);
        plan_times.push_back(seconds_since(t0));
    }
    auto t0 = std::chrono::steady_clock::now();
    Schedule naive = plan_schedule(rig, sampling, naive_options);
    double naive_time = seconds_since(t0);

    // The bound works on the node-level costs (cheapest branch pairing per move).
    t0 = std::chrono::steady_clock::now();
    PlanProblem problem = make_plan_problem(rig, sampling);
    NodeCosts costs(problem);
    double costs_time = seconds_since(t0);
    std::vector<int> order = optimize_order(costs);
    double node_path = path_cost(costs, order);
    t0 = std::chrono::steady_clock::now();
    LowerBound bound = path_lower_bound(costs, node_path, bound_iterations);
    double bound_time = seconds_since(t0);
    // The same bound with free axes continuous (moves touching a free node ignore them).
    LowerBound relaxed = path_lower_bound(NodeCosts(problem, true), node_path, bound_iterations);

    fmt::print("sampling {}: {} pairs, {} scheduled, {} excluded\n", sampling_name,
               sampling.pair_count(), optimized.steps.size(), optimized.excluded.size());
    fmt::print("  lower bound (moves)        {:10.2f} s   ({} subgradient iterations, {:.2f} s)\n",
               bound.value, bound.iterations, bound_time);
    fmt::print("  lower bound, free axes continuous {:.2f} s   ({} iterations)\n", relaxed.value,
               relaxed.iterations);
    fmt::print("  optimized order (moves)    {:10.2f} s   node-level path {:.2f} s\n",
               optimized.moves_s, node_path);
    fmt::print("  naive order (moves)        {:10.2f} s\n", naive.moves_s);
    fmt::print("  ratio optimized / bound    {:10.4f}\n", optimized.moves_s / bound.value);
    fmt::print("  ratio optimized / bound with free axes continuous {:.4f}\n",
               optimized.moves_s / relaxed.value);
    fmt::print("  ratio naive / optimized    {:10.4f}\n", naive.moves_s / optimized.moves_s);
    fmt::print("  total incl. settle+exposure: optimized {} ({:.1f} s), naive {} ({:.1f} s)\n",
               format_hms(optimized.total_s), optimized.total_s, format_hms(naive.total_s),
               naive.total_s);
    fmt::print(
        "  planning time optimized: median {:.3f} s of {} runs (min {:.3f}, max {:.3f}); "
        "node costs {:.3f} s; naive {:.3f} s\n",
        median(plan_times), runs, *std::min_element(plan_times.begin(), plan_times.end()),
        *std::max_element(plan_times.begin(), plan_times.end()), costs_time, naive_time);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    std::setvbuf(stdout, nullptr, _IOLBF, 0);
    // Usage: bench_planner [runs of the default] [runs of bonn-81, 0 to skip]
    int runs = argc > 1 ? std::max(1, std::stoi(argv[1])) : 5;
    int bonn_runs = argc > 2 ? std::stoi(argv[2]) : 1;
    run("tensortextures-777", runs, 2000);
    // bonn-81 has 6561 pairs: each spanning tree of the bound costs ~43 M edge looks.
    if (bonn_runs > 0) run("bonn-81", bonn_runs, 150);
    return 0;
}
