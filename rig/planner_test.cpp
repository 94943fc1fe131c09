#include "rig/planner.h"

#include <catch2/catch.hpp>

#include <algorithm>
#include <numeric>
#include <random>

using namespace btf;

namespace {

Sampling small_sampling() {
    return parse_sampling_yaml(
        "views: [{theta_deg: 0, count: 1}, {theta_deg: 30, count: 4}, {theta_deg: 60, count: 4}]\n"
        "lights: [{theta_deg: 0, count: 1}, {theta_deg: 45, count: 4}]\n",
        "small.yaml");
}

// A tiny problem: the first `n` nodes of the small sampling.
PlanProblem tiny_problem(size_t n) {
    PlanProblem p = make_plan_problem(load_rig("arm4"), small_sampling());
    p.nodes.resize(n);
    return p;
}

}  // namespace

TEST_CASE("MoveTimer equals coordinated_move_time") {
    RigModel rig = load_rig("arm4");
    MoveTimer timer(rig);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> u(-400, 400);
    for (int i = 0; i < 1000; ++i) {
        AxisPositions a, b;
        for (int k = 0; k < kAxisCount; ++k) {
            a.deg[k] = u(rng);
            b.deg[k] = i % 3 == 0 ? a.deg[k] + 1e-3 * u(rng) : u(rng);  // short moves too
        }
        CHECK(timer(a, b) == Approx(move_time(rig, a, b)).epsilon(1e-12));
    }
}

TEST_CASE("plan problem: pairs below the minimum separation are excluded with the reason") {
    RigModel rig = load_rig("arm4");
    Sampling s = load_sampling("tensortextures-777");
    PlanProblem p = make_plan_problem(rig, s);
    CHECK(p.nodes.size() + p.excluded.size() == 777);
    // (0, 0) is 0 deg apart; 8 views at 45 deg sit 5 deg below 8 lights at 50 deg.
    REQUIRE(p.excluded.size() == 9);
    CHECK(p.excluded[0].view == 0);
    CHECK(p.excluded[0].light == 0);
    CHECK(p.excluded[0].reason ==
          "camera and light 0.00 deg apart, below the rig's minimum separation of 6 deg");
    for (const ExcludedPair& e : p.excluded) {
        double sep =
            s.views[e.view].direction.angle_to(s.lights[e.light].direction).degrees().value;
        CHECK(sep < 6);
    }
    for (const PlanNode& n : p.nodes)
        CHECK(s.views[n.view].direction.angle_to(s.lights[n.light].direction).degrees().value >= 6);

    rig.min_separation_deg = 0;
    CHECK(make_plan_problem(rig, s).excluded.size() == 0);
}

TEST_CASE("plan problem: pairs beyond the tilt limits are excluded as unreachable") {
    RigModel rig = load_rig("arm4");
    rig.axis(Axis::CameraTilt).max_deg = 50;
    Sampling s = load_sampling("tensortextures-777");
    PlanProblem p = make_plan_problem(rig, s);
    int unreachable = 0;
    for (const ExcludedPair& e : p.excluded)
        if (e.reason.find("unreachable") == 0) {
            ++unreachable;
            CHECK(s.views[e.view].direction.theta_deg().value > 50);
            CHECK_THAT(e.reason, Catch::Contains("outside camera_tilt [0, 50]"));
        }
    CHECK(unreachable == 16 * 21);
}

TEST_CASE("node costs are the cheapest branch pairing, symmetric") {
    PlanProblem p = tiny_problem(12);
    NodeCosts c(p);
    REQUIRE(c.size() == 13);
    for (int a = 0; a < c.size(); ++a)
        for (int b = 0; b < c.size(); ++b) {
            CHECK(c(a, b) == c(b, a));
            if (a == 0 || b == 0 || a == b) continue;
            double best = 1e300;
            for (const auto& x : p.nodes[a - 1].branches)
                for (const auto& y : p.nodes[b - 1].branches)
                    best = std::min(best, move_time(p.rig, x, y));
            CHECK(c(a, b) == Approx(best).epsilon(1e-6));
        }
}

TEST_CASE("best_branches is the exact optimum for a fixed order and greedy is no better") {
    PlanProblem p = tiny_problem(6);
    // Thin the free nodes' candidates so brute force stays small.
    for (auto& n : p.nodes) n.branches.resize(std::min<size_t>(n.branches.size(), 4));
    std::vector<int> order = {3, 0, 5, 1, 4, 2};
    BranchChoice dp = best_branches(p, order);
    double brute = 1e300;
    std::vector<int> pick(order.size(), 0);
    while (true) {
        double t = 0;
        AxisPositions at = p.home;
        for (size_t k = 0; k < order.size(); ++k) {
            const auto& next = p.nodes[order[k]].branches[pick[k]];
            t += move_time(p.rig, at, next);
            at = next;
        }
        brute = std::min(brute, t);
        size_t k = 0;
        while (k < pick.size() && ++pick[k] == int(p.nodes[order[k]].branches.size()))
            pick[k++] = 0;
        if (k == pick.size()) break;
    }
    CHECK(dp.moves_s == Approx(brute));
    CHECK(greedy_branches(p, order).moves_s >= dp.moves_s - 1e-9);
    double sum = std::accumulate(dp.move_s.begin(), dp.move_s.end(), 0.0);
    CHECK(sum == Approx(dp.moves_s));
}

TEST_CASE(
    "the order search finds the brute-force optimum on a tiny problem and the bound is below it") {
    PlanProblem p = tiny_problem(8);
    NodeCosts c(p);
    std::vector<int> perm(8);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do best = std::min(best, path_cost(c, perm));
    while (std::next_permutation(perm.begin(), perm.end()));

    std::vector<int> order = optimize_order(c);
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    CHECK(sorted == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7});
    CHECK(path_cost(c, order) == Approx(best));

    LowerBound lb = path_lower_bound(c, path_cost(c, order));
    CHECK(lb.value <= best + 1e-6);
    CHECK(lb.value >= 0.8 * best);
}

TEST_CASE("the branch-aware order is close to the lower bound on a small sampling") {
    PlanProblem p = make_plan_problem(load_rig("arm4"), small_sampling());
    NodeCosts c(p);
    std::vector<int> order = optimize_order(p, c);
    REQUIRE(order.size() == p.nodes.size());
    double moves = best_branches(p, order).moves_s;
    LowerBound lb = path_lower_bound(c, moves, 400);
    INFO("moves " << moves << " bound " << lb.value);
    CHECK(lb.value <= moves);
    CHECK(moves <= 1.04 * lb.value);
    std::vector<int> naive(p.nodes.size());
    std::iota(naive.begin(), naive.end(), 0);
    CHECK(moves < 0.8 * greedy_branches(p, naive).moves_s);
}
