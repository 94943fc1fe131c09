// The schedule planner's parts: the feasible pairs with their axis branches, node-level
// move costs (the cheapest branch pairing), the order search (construction + 2-opt/Or-opt
// local search with perturbations), the exact branch choice for a fixed order (Viterbi),
// and a Held-Karp-style Lagrangian spanning-tree lower bound on any order.
// plan_schedule (rig/schedule.h) puts them together; bench/ measures them.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "core/cancel.h"
#include "rig/kinematics.h"
#include "rig/schedule.h"

namespace btf {

/// A feasible pair and every axis configuration that captures it.
struct PlanNode {
    int view = 0, light = 0;
    std::vector<AxisPositions> branches;
    /// Free axes (view or light at the pole): their branches are candidates on a grid.
    bool free_turntable = false, free_light_azimuth = false;
};

/// The pairs to schedule (views by id, then lights by id) and the ones left out.
struct PlanProblem {
    RigModel rig;
    AxisPositions home;
    std::vector<PlanNode> nodes;
    std::vector<ExcludedPair> excluded;
};

/// The planner's work bounds: pairs of a sampling (bonn-81 has 6561; the node cost table
/// is their square in floats) and axis configurations per pair (the rig model's axis ranges
/// of at most two turns give far fewer, and free axes at the poles a grid of candidates).
inline constexpr size_t kMaxPlanPairs = 16384;
inline constexpr size_t kMaxPlanBranches = size_t(1) << 15;

/// Splits the sampling's pairs into feasible nodes and excluded pairs (separation below the
/// rig's minimum, or no axis configuration inside the limits). InputError beyond the work
/// bounds above.
PlanProblem make_plan_problem(const RigModel& rig, const Sampling& sampling,
                              const IkOptions& ik = {});

/// The same problem with each node's turntable branches limited to one turn, [lo, lo + 360)
/// (nodes with no branch there keep all of theirs). Ordering on it cannot wind the
/// turntable into its limits, which the cheapest-pairing node costs ignore.
PlanProblem one_turn_problem(const PlanProblem& problem, double lo);

/// coordinated_move_time for one rig without the general code's overhead (same value).
class MoveTimer {
  public:
    explicit MoveTimer(const RigModel& rig);
    double operator()(const AxisPositions& from, const AxisPositions& to) const;

  private:
    std::array<double, kAxisCount> inv_rate_, inv_accel_;
};

/// Symmetric node-level move costs over home (index 0) and the nodes (node i at i + 1):
/// the cheapest move over every pairing of the two ends' branches.
class NodeCosts {
  public:
    /// With `relax_free_axes`, a move touching a free node ignores the free axes' travel
    /// (and the light azimuth's, which follows a free turntable): a lower bound on the move
    /// for any value of the free axes, not only the grid candidates.
    explicit NodeCosts(const PlanProblem& problem, bool relax_free_axes = false);
    int size() const { return n_; }
    double operator()(int a, int b) const { return c_[size_t(a) * size_t(n_) + size_t(b)]; }
    const float* row(int a) const { return c_.data() + size_t(a) * size_t(n_); }

  private:
    int n_ = 0;
    std::vector<float> c_;  // float: bonn-81 has 6562^2 entries
};

/// Cost of visiting `order` (node indices, home excluded) starting from home, under `costs`.
double path_cost(const NodeCosts& costs, std::span<const int> order);

struct OrderSearchOptions {
    uint64_t seed = 1;
    int perturbations = 1000;         ///< kicks of the node-level iterated local search
    int branch_perturbations = 1000;  ///< kicks of the branch-aware search that follows
    /// Asked before each kick; when it says stop, the search throws btf::Cancelled.
    CancelCheck cancel;
};

/// An order of all nodes (indices into PlanProblem::nodes) with low path_cost from home.
std::vector<int> optimize_order(const NodeCosts& costs, const OrderSearchOptions& options = {});
/// The node-level order refined on the real objective: consecutive steps at their chosen
/// branches (free axes and duplicates re-picked for their neighbours). `costs` are the
/// problem's node costs (for the start and the neighbour lists).
std::vector<int> optimize_order(const PlanProblem& problem, const NodeCosts& costs,
                                const OrderSearchOptions& options = {});

/// Branch choice for a fixed order and the resulting move times (move_s[k]: into step k).
struct BranchChoice {
    std::vector<int> branch;
    std::vector<double> move_s;
    double moves_s = 0;
};
/// The branches minimising the total move time for this order (dynamic programming).
BranchChoice best_branches(const PlanProblem& problem, std::span<const int> order);
/// At each step the branch cheapest to reach from where the rig is (the naive planner).
BranchChoice greedy_branches(const PlanProblem& problem, std::span<const int> order);

/// A lower bound on path_cost of every order: the Lagrangian relaxation of the Hamiltonian
/// path from home to a free end as a minimum spanning tree (Held & Karp), with node
/// penalties found by subgradient ascent. `upper_bound`: a known path cost (step sizes).
struct LowerBound {
    double value = 0;
    int iterations = 0;
};
LowerBound path_lower_bound(const NodeCosts& costs, double upper_bound, int max_iterations = 600);

}  // namespace btf
