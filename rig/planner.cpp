#include "rig/planner.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <thread>

#include "core/error.h"

namespace btf {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// Improvements smaller than this (seconds) are noise, not progress.
constexpr double kEps = 1e-9;

std::string unreachable_reason(const RigModel& rig, const ViewLight& vl) {
    auto outside = [](const AxisSpec& a, double theta) {
        return !a.contains(theta) && !a.contains(-theta);
    };
    const AxisSpec& cam = rig.axis(Axis::CameraTilt);
    const AxisSpec& light = rig.axis(Axis::LightTilt);
    double tv = vl.view.theta_deg().value, tl = vl.light.theta_deg().value;
    if (outside(cam, tv))
        return fmt::format("unreachable: view theta {:.2f} deg is outside camera_tilt [{}, {}]", tv,
                           cam.min_deg, cam.max_deg);
    if (outside(light, tl))
        return fmt::format("unreachable: light theta {:.2f} deg is outside light_tilt [{}, {}]", tl,
                           light.min_deg, light.max_deg);
    return "unreachable: no axis configuration inside the limits realises this pair";
}

}  // namespace

PlanProblem make_plan_problem(const RigModel& rig, const Sampling& sampling, const IkOptions& ik) {
    // The node costs are a table of (pairs + 1)^2 floats, each the cheapest over every
    // pairing of two nodes' branches: bound both before any of it is built.
    if (sampling.pair_count() > kMaxPlanPairs)
        throw InputError("sampling '" + sampling.name + "'",
                         fmt::format("{} views x {} lights = {} pairs; the planner handles at "
                                     "most {} (its cost table grows with their square)",
                                     sampling.views.size(), sampling.lights.size(),
                                     sampling.pair_count(), kMaxPlanPairs));
    PlanProblem p;
    p.rig = rig;
    p.home = home_positions(rig);
    for (const SampleDirection& v : sampling.views) {
        for (const SampleDirection& l : sampling.lights) {
            ViewLight vl{v.direction, l.direction};
            if (auto why = separation_problem(rig, vl)) {
                p.excluded.push_back({v.id, l.id, *why});
                continue;
            }
            std::vector<AxisPositions> branches = inverse_kinematics(rig, vl, ik);
            if (branches.size() > kMaxPlanBranches)
                throw InputError("rig '" + rig.name + "'",
                                 fmt::format("view {} light {} has {} axis configurations; the "
                                             "planner handles at most {} (narrow the axis limits)",
                                             v.id, l.id, branches.size(), kMaxPlanBranches));
            if (branches.empty()) {
                p.excluded.push_back({v.id, l.id, unreachable_reason(rig, vl)});
                continue;
            }
            p.nodes.push_back(
                {v.id, l.id, std::move(branches), at_pole(vl.view), at_pole(vl.light)});
        }
    }
    return p;
}

PlanProblem one_turn_problem(const PlanProblem& problem, double lo) {
    PlanProblem out = problem;
    for (PlanNode& node : out.nodes) {
        std::vector<AxisPositions> kept;
        for (const AxisPositions& b : node.branches)
            if (b[Axis::Turntable] >= lo - 1e-9 && b[Axis::Turntable] < lo + 360 - 1e-9)
                kept.push_back(b);
        if (!kept.empty()) node.branches = std::move(kept);
    }
    return out;
}

MoveTimer::MoveTimer(const RigModel& rig) {
    for (Axis a : kAllAxes) {
        AxisDynamics d = rig.axis(a).dynamics();
        inv_rate_[size_t(a)] = 1.0 / d.max_rate;
        inv_accel_[size_t(a)] = 1.0 / d.accel;
    }
}

double MoveTimer::operator()(const AxisPositions& from, const AxisPositions& to) const {
    // In path-progress units (0..1) the coordinated move has rate 1/kv and acceleration
    // 1/ka, where kv and ka are the largest per-axis |d|/rate and |d|/accel (motion.h).
    double kv = 0, ka = 0;
    for (int i = 0; i < kAxisCount; ++i) {
        double d = std::abs(to.deg[i] - from.deg[i]);
        kv = std::max(kv, d * inv_rate_[i]);
        ka = std::max(ka, d * inv_accel_[i]);
    }
    if (ka == 0) return 0;
    return kv * kv >= ka ? kv + ka / kv : 2 * std::sqrt(ka);
}

NodeCosts::NodeCosts(const PlanProblem& problem, bool relax_free_axes)
    : n_(int(problem.nodes.size()) + 1) {
    MoveTimer timer(problem.rig);
    std::vector<AxisPositions> home = {problem.home};
    std::vector<const std::vector<AxisPositions>*> branches(n_);
    branches[0] = &home;
    for (int i = 1; i < n_; ++i) branches[i] = &problem.nodes[i - 1].branches;
    // Per index: which axes a relaxed move ignores.
    std::vector<std::array<bool, kAxisCount>> ignore(n_, std::array<bool, kAxisCount>{});
    if (relax_free_axes)
        for (int i = 1; i < n_; ++i) {
            const PlanNode& node = problem.nodes[i - 1];
            ignore[i][size_t(Axis::Turntable)] = node.free_turntable;
            ignore[i][size_t(Axis::LightAzimuth)] = node.free_turntable || node.free_light_azimuth;
        }
    c_.assign(size_t(n_) * size_t(n_), 0.0f);
    // Rows are shared out to threads; each cell pair (a, b), (b, a) is written by one.
    std::atomic<int> next_row{0};
    auto work = [&] {
        for (int a = next_row++; a < n_; a = next_row++) {
            for (int b = a + 1; b < n_; ++b) {
                double best = kInf;
                for (const AxisPositions& pa : *branches[a])
                    for (AxisPositions pb : *branches[b]) {
                        for (int k = 0; k < kAxisCount; ++k)
                            if (ignore[a][k] || ignore[b][k]) pb.deg[k] = pa.deg[k];
                        best = std::min(best, timer(pa, pb));
                    }
                c_[size_t(a) * n_ + b] = c_[size_t(b) * n_ + a] = float(best);
            }
        }
    };
    unsigned threads = std::max(1u, std::min(std::thread::hardware_concurrency(), 8u));
    std::vector<std::thread> pool;
    for (unsigned t = 1; t < threads; ++t) pool.emplace_back(work);
    work();
    for (auto& t : pool) t.join();
}

double path_cost(const NodeCosts& costs, std::span<const int> order) {
    double sum = 0;
    int prev = 0;
    for (int node : order) {
        sum += costs(prev, node + 1);
        prev = node + 1;
    }
    return sum;
}

namespace {

// Node-level costs as a search objective: no branch state.
struct NodeObjective {
    const NodeCosts& costs;
    int size() const { return costs.size(); }
    double operator()(int a, int b) const { return costs(a, b); }
    bool rebranch(int, int, int) { return false; }
    std::vector<int> state() const { return {}; }
    void restore(const std::vector<int>&) {}
};

// The real objective: every index (0 = home) sits at its chosen branch; a move costs the
// coordinated move between the chosen branches. rebranch() re-picks one node's branch for
// its current neighbours, which resolves free axes and 0/360 duplicates.
class BranchObjective {
  public:
    BranchObjective(const PlanProblem& problem, std::vector<int> choice)
        : timer_(problem.rig), choice_(std::move(choice)) {
        branches_.push_back({problem.home});
        for (const PlanNode& n : problem.nodes) branches_.push_back(n.branches);
    }
    int size() const { return int(branches_.size()); }
    const AxisPositions& at(int a) const { return branches_[a][choice_[a]]; }
    double operator()(int a, int b) const { return timer_(at(a), at(b)); }
    bool rebranch(int a, int prev, int next) {
        const auto& bs = branches_[a];
        if (bs.size() < 2) return false;
        auto around = [&](const AxisPositions& x) {
            return (prev >= 0 ? timer_(at(prev), x) : 0) + (next >= 0 ? timer_(x, at(next)) : 0);
        };
        double now = around(at(a));
        int best = choice_[a];
        for (int k = 0; k < int(bs.size()); ++k) {
            double c = around(bs[k]);
            if (c < now - kEps) {
                now = c;
                best = k;
            }
        }
        if (best == choice_[a]) return false;
        choice_[a] = best;
        return true;
    }
    std::vector<int> state() const { return choice_; }
    void restore(const std::vector<int>& s) { choice_ = s; }

  private:
    MoveTimer timer_;
    std::vector<std::vector<AxisPositions>> branches_;
    std::vector<int> choice_;
};

// An open path over the objective's indices starting at 0 (home), improved in place by
// 2-opt, Or-opt and re-branching moves restricted to each node's nearest neighbours
// (by the node-level costs).
template <class Cost>
class PathSearch {
  public:
    PathSearch(Cost& c, const NodeCosts& proximity, int neighbours)
        : c_(c), m_(c.size()), pos_(m_) {
        near_.resize(m_);
        std::vector<int> idx(m_);
        for (int a = 0; a < m_; ++a) {
            idx.resize(m_);
            std::iota(idx.begin(), idx.end(), 0);
            idx.erase(idx.begin() + a);
            int k = std::min<int>(neighbours, int(idx.size()));
            std::partial_sort(idx.begin(), idx.begin() + k, idx.end(), [&](int x, int y) {
                double cx = proximity(a, x), cy = proximity(a, y);
                return cx < cy || (cx == cy && x < y);
            });
            near_[a].assign(idx.begin(), idx.begin() + k);
        }
    }

    void set_path(std::vector<int> p) {
        p_ = std::move(p);
        reindex(0, m_ - 1);
    }
    const std::vector<int>& path() const { return p_; }

    double cost() const {
        double s = 0;
        for (int i = 0; i + 1 < m_; ++i) s += c_(p_[i], p_[i + 1]);
        return s;
    }

    // Local search from the given active nodes until no improving move is left.
    void improve(std::vector<int> active) {
        std::vector<char> queued(m_, 0);
        for (int a : active) queued[a] = 1;
        while (!active.empty()) {
            int a = active.back();
            active.pop_back();
            queued[a] = 0;
            std::vector<int> touched;
            if (two_opt(a, touched) || or_opt(a, touched) || rebranch(a, touched)) {
                touched.push_back(a);
                for (int t : touched)
                    if (!queued[t]) {
                        queued[t] = 1;
                        active.push_back(t);
                    }
            }
        }
    }

    void improve_all() {
        std::vector<int> all(m_);
        std::iota(all.begin(), all.end(), 0);
        improve(all);
    }

    // Double bridge on a window: A B C D -> A C B D. Returns the nodes next to the cuts.
    std::vector<int> kick(std::mt19937_64& rng, int window) {
        if (m_ < 5) return {};
        int span = std::min(window, m_ - 1);
        std::uniform_int_distribution<int> start(1, m_ - span);
        int a = start(rng);
        std::uniform_int_distribution<int> cut(1, std::max(1, span - 1));
        int b = std::min(a + cut(rng), m_ - 1), c = std::min(b + cut(rng), m_);
        if (!(a < b && b < c)) return {};
        std::vector<int> np(p_.begin(), p_.begin() + a);
        np.insert(np.end(), p_.begin() + b, p_.begin() + c);
        np.insert(np.end(), p_.begin() + a, p_.begin() + b);
        np.insert(np.end(), p_.begin() + c, p_.end());
        std::vector<int> ends = {p_[a - 1], p_[a], p_[b - 1], p_[b], p_[c - 1]};
        if (c < m_) ends.push_back(p_[c]);
        p_ = std::move(np);
        reindex(a, c - 1);
        return ends;
    }

  private:
    double d(int i, int j) const { return j >= m_ || i >= m_ ? 0 : c_(p_[i], p_[j]); }

    void reindex(int lo, int hi) {
        for (int i = lo; i <= hi; ++i) pos_[p_[i]] = i;
    }

    void reverse(int lo, int hi, std::vector<int>& touched) {
        touched.push_back(p_[lo]);
        touched.push_back(p_[hi]);
        if (lo > 0) touched.push_back(p_[lo - 1]);
        if (hi + 1 < m_) touched.push_back(p_[hi + 1]);
        std::reverse(p_.begin() + lo, p_.begin() + hi + 1);
        reindex(lo, hi);
    }

    // Reversing p[lo..hi] replaces edges (lo-1, lo) and (hi, hi+1) (the latter absent at the
    // path's end) by (lo-1, hi) and (lo, hi+1). Position 0 (home) never moves.
    double reversal_gain(int lo, int hi) const {
        double removed = d(lo - 1, lo) + d(hi, hi + 1);
        double added = c_(p_[lo - 1], p_[hi]) + (hi + 1 < m_ ? c_(p_[lo], p_[hi + 1]) : 0);
        return removed - added;
    }

    bool rebranch(int a, std::vector<int>& touched) {
        int i = pos_[a];
        int prev = i > 0 ? p_[i - 1] : -1, next = i + 1 < m_ ? p_[i + 1] : -1;
        if (i == 0 || !c_.rebranch(a, prev, next)) return false;
        touched.push_back(prev);
        if (next >= 0) touched.push_back(next);
        return true;
    }

    bool two_opt(int a, std::vector<int>& touched) {
        int i = pos_[a];
        for (int c : near_[a]) {
            int j = pos_[c];
            // New edge (a, c) with a before c: reverse p[i+1..j]; with c before a: p[j+1..i].
            // Or with a's successor/predecessor swapped in: reverse p[i..j-1] / p[j..i-1].
            int lo1 = std::min(i, j) + 1, hi1 = std::max(i, j);
            if (hi1 > lo1 && reversal_gain(lo1, hi1) > kEps) {
                reverse(lo1, hi1, touched);
                return true;
            }
            if (i < j && i >= 1 && j - 1 > i && reversal_gain(i, j - 1) > kEps) {
                // (p[i-1], p[j-1]) and (p[i], p[j]) = (a, c)
                reverse(i, j - 1, touched);
                return true;
            }
            if (j < i && j >= 1 && i - 1 > j && reversal_gain(j, i - 1) > kEps) {
                reverse(j, i - 1, touched);
                return true;
            }
        }
        // The open end: reverse the tail after a.
        if (i >= 0 && i + 2 < m_ && reversal_gain(i + 1, m_ - 1) > kEps) {
            reverse(i + 1, m_ - 1, touched);
            return true;
        }
        return false;
    }

    // Moves the segment of 1..3 nodes starting or ending at a next to a neighbour of its ends.
    bool or_opt(int a, std::vector<int>& touched) {
        int ia = pos_[a];
        if (ia == 0) return false;
        for (int len = 1; len <= 3; ++len) {
            for (int s : {ia, ia - len + 1}) {
                int e = s + len - 1;
                if (s < 1 || e >= m_) continue;
                double removed = d(s - 1, s) + d(e, e + 1) - d(s - 1, e + 1);
                if (removed <= kEps) continue;
                int first = p_[s], last = p_[e];
                for (int end : {first, last}) {
                    for (int x : near_[end]) {
                        int k = pos_[x];
                        // Insert between positions k and k+1, or k-1 and k.
                        for (int at : {k, k - 1}) {
                            if (at < 0 || (at >= s - 1 && at <= e)) continue;
                            double link = at + 1 < m_ ? c_(p_[at], p_[at + 1]) : 0;
                            double fwd =
                                c_(p_[at], first) + (at + 1 < m_ ? c_(last, p_[at + 1]) : 0) - link;
                            double rev =
                                c_(p_[at], last) + (at + 1 < m_ ? c_(first, p_[at + 1]) : 0) - link;
                            bool reversed = rev < fwd;
                            if (removed - std::min(fwd, rev) > kEps) {
                                move_segment(s, e, at, reversed, touched);
                                return true;
                            }
                        }
                    }
                }
            }
        }
        return false;
    }

    // Moves p[s..e] to sit after position `at` (outside s-1..e), optionally reversed.
    void move_segment(int s, int e, int at, bool reversed, std::vector<int>& touched) {
        touched.push_back(p_[s - 1]);
        if (e + 1 < m_) touched.push_back(p_[e + 1]);
        touched.push_back(p_[at]);
        if (at + 1 < m_) touched.push_back(p_[at + 1]);
        std::vector<int> seg(p_.begin() + s, p_.begin() + e + 1);
        if (reversed) std::reverse(seg.begin(), seg.end());
        int len = e - s + 1;
        if (at > e) {
            // Shift p[e+1..at] left by len, put the segment after it.
            std::copy(p_.begin() + e + 1, p_.begin() + at + 1, p_.begin() + s);
            std::copy(seg.begin(), seg.end(), p_.begin() + at - len + 1);
            reindex(s, at);
        } else {
            // at < s - 1: shift p[at+1..s-1] right by len, the segment goes at at+1.
            std::copy_backward(p_.begin() + at + 1, p_.begin() + s, p_.begin() + e + 1);
            std::copy(seg.begin(), seg.end(), p_.begin() + at + 1);
            reindex(at + 1, e);
        }
    }

    Cost& c_;
    int m_;
    std::vector<int> p_, pos_;
    std::vector<std::vector<int>> near_;
};

std::vector<int> nearest_neighbour_path(const NodeCosts& c) {
    int m = c.size();
    std::vector<int> p = {0};
    std::vector<char> used(m, 0);
    used[0] = 1;
    for (int k = 1; k < m; ++k) {
        int cur = p.back(), best = -1;
        for (int j = 1; j < m; ++j)
            if (!used[j] && (best < 0 || c(cur, j) < c(cur, best))) best = j;
        used[best] = 1;
        p.push_back(best);
    }
    return p;
}

}  // namespace

namespace {

// Iterated local search: local optimum, then kicks (a double bridge in a window), keeping
// a kicked path when it is no worse. Deterministic for a given seed.
template <class Cost>
std::vector<int> iterated_search(Cost& cost, const NodeCosts& proximity, std::vector<int> start,
                                 uint64_t seed, int perturbations, const CancelCheck& cancel) {
    PathSearch<Cost> search(cost, proximity, 10);
    search.set_path(std::move(start));
    search.improve_all();
    std::vector<int> best = search.path();
    std::vector<int> best_state = cost.state();
    double best_cost = search.cost();
    std::mt19937_64 rng(seed);
    // Small problems need far fewer kicks.
    perturbations = std::min(perturbations, 10 * cost.size());
    for (int k = 0; k < perturbations; ++k) {
        check_cancel(cancel, "plan");
        std::vector<int> ends = search.kick(rng, 50);
        search.improve(ends);
        double c = search.cost();
        if (c <= best_cost + kEps) {
            best_cost = std::min(best_cost, c);
            best = search.path();
            best_state = cost.state();
        } else {
            search.set_path(best);
            cost.restore(best_state);
        }
    }
    return best;
}

std::vector<int> to_order(const std::vector<int>& path) {
    std::vector<int> order;
    for (size_t i = 1; i < path.size(); ++i) order.push_back(path[i] - 1);
    return order;
}

std::vector<int> to_path(std::span<const int> order) {
    std::vector<int> path = {0};
    for (int n : order) path.push_back(n + 1);
    return path;
}

}  // namespace

std::vector<int> optimize_order(const NodeCosts& costs, const OrderSearchOptions& options) {
    if (costs.size() <= 1) return {};
    NodeObjective objective{costs};
    return to_order(iterated_search(objective, costs, nearest_neighbour_path(costs), options.seed,
                                    options.perturbations, options.cancel));
}

std::vector<int> optimize_order(const PlanProblem& problem, const NodeCosts& costs,
                                const OrderSearchOptions& options) {
    if (problem.nodes.empty()) return {};
    std::vector<int> order = optimize_order(costs, options);
    BranchChoice start = best_branches(problem, order);
    // Branch state is indexed by node (+1), not by position.
    std::vector<int> by_node(order.size() + 1, 0);
    for (size_t k = 0; k < order.size(); ++k) by_node[order[k] + 1] = start.branch[k];
    BranchObjective objective(problem, by_node);
    return to_order(iterated_search(objective, costs, to_path(order), options.seed + 1,
                                    options.branch_perturbations, options.cancel));
}

BranchChoice best_branches(const PlanProblem& problem, std::span<const int> order) {
    MoveTimer timer(problem.rig);
    size_t n = order.size();
    std::vector<std::vector<double>> cost(n);
    std::vector<std::vector<int>> from(n);
    for (size_t k = 0; k < n; ++k) {
        const auto& cur = problem.nodes[order[k]].branches;
        cost[k].assign(cur.size(), kInf);
        from[k].assign(cur.size(), 0);
        for (size_t b = 0; b < cur.size(); ++b) {
            if (k == 0) {
                cost[k][b] = timer(problem.home, cur[b]);
                continue;
            }
            const auto& prev = problem.nodes[order[k - 1]].branches;
            for (size_t a = 0; a < prev.size(); ++a) {
                double c = cost[k - 1][a] + timer(prev[a], cur[b]);
                if (c < cost[k][b]) {
                    cost[k][b] = c;
                    from[k][b] = int(a);
                }
            }
        }
    }
    BranchChoice out;
    out.branch.assign(n, 0);
    if (n == 0) return out;
    out.branch[n - 1] =
        int(std::min_element(cost[n - 1].begin(), cost[n - 1].end()) - cost[n - 1].begin());
    for (size_t k = n - 1; k > 0; --k) out.branch[k - 1] = from[k][out.branch[k]];
    AxisPositions at = problem.home;
    for (size_t k = 0; k < n; ++k) {
        const AxisPositions& next = problem.nodes[order[k]].branches[out.branch[k]];
        out.move_s.push_back(move_time(problem.rig, at, next));
        out.moves_s += out.move_s.back();
        at = next;
    }
    return out;
}

BranchChoice greedy_branches(const PlanProblem& problem, std::span<const int> order) {
    MoveTimer timer(problem.rig);
    BranchChoice out;
    AxisPositions at = problem.home;
    for (int node : order) {
        const auto& branches = problem.nodes[node].branches;
        int best = 0;
        for (int b = 1; b < int(branches.size()); ++b)
            if (timer(at, branches[b]) < timer(at, branches[best])) best = b;
        out.branch.push_back(best);
        out.move_s.push_back(move_time(problem.rig, at, branches[best]));
        out.moves_s += out.move_s.back();
        at = branches[best];
    }
    return out;
}

LowerBound path_lower_bound(const NodeCosts& costs, double upper_bound, int max_iterations) {
    // Vertices: 0 = home (degree 1 in a path from home), 1..m-1 the nodes (degree 2), and a
    // dummy end D (degree 1) joined to every node at cost 0: every path from home becomes a
    // home-D Hamiltonian path, i.e. a spanning tree with those degrees.
    int m = costs.size();
    LowerBound out;
    if (m <= 1) return out;
    int nv = m + 1, dummy = m;
    std::vector<double> pi(nv, 0.0), target(nv, 2.0);
    target[0] = target[dummy] = 1.0;
    std::vector<double> key(nv), g(nv), g_prev(nv, 0.0);
    std::vector<int> parent(nv), deg(nv), outside(nv);
    double step_scale = 2.0, best = -kInf;
    int since_best = 0;
    for (int it = 0; it < max_iterations; ++it) {
        out.iterations = it + 1;
        // Prim's algorithm on the complete graph with penalised weights; `outside` holds the
        // vertices not yet in the tree (swap-removed as they join).
        std::fill(key.begin(), key.end(), kInf);
        std::fill(deg.begin(), deg.end(), 0);
        std::iota(outside.begin(), outside.end(), 0);
        int left = nv;
        key[0] = 0;
        parent[0] = -1;
        double tree = 0;
        while (left > 0) {
            int bi = 0;
            for (int k = 1; k < left; ++k)
                if (key[outside[k]] < key[outside[bi]]) bi = k;
            int u = outside[bi];
            outside[bi] = outside[--left];
            tree += key[u];
            if (parent[u] >= 0) {
                ++deg[u];
                ++deg[parent[u]];
            }
            if (u == dummy) {
                // The dummy joins every node (not home) at cost 0 + penalties.
                for (int k = 0; k < left; ++k) {
                    int v = outside[k];
                    double w = v == 0 ? kInf : pi[v] + pi[dummy];
                    if (w < key[v]) key[v] = w, parent[v] = u;
                }
                continue;
            }
            const float* row = costs.row(u);
            double pu = pi[u];
            for (int k = 0; k < left; ++k) {
                int v = outside[k];
                double w = v == dummy ? (u == 0 ? kInf : pu + pi[dummy]) : row[v] + pu + pi[v];
                if (w < key[v]) key[v] = w, parent[v] = u;
            }
        }
        double value = tree;
        for (int v = 0; v < nv; ++v) value -= target[v] * pi[v];
        if (value > best + 1e-9) {
            best = value;
            since_best = 0;
        } else if (++since_best >= 15) {
            step_scale /= 2;
            since_best = 0;
        }
        double norm = 0;
        for (int v = 0; v < nv; ++v) {
            g[v] = deg[v] - target[v];
            norm += g[v] * g[v];
        }
        if (norm == 0) break;  // the tree is a path: the bound is exact
        if (step_scale < 1e-6) break;
        double step = step_scale * std::max(upper_bound - value, 1e-3) / norm;
        for (int v = 0; v < nv; ++v) {
            // A little momentum against zig-zagging (Volgenant & Jonker).
            double dir = 0.7 * g[v] + 0.3 * g_prev[v];
            pi[v] += step * dir;
            g_prev[v] = g[v];
        }
    }
    out.value = std::max(best, 0.0);
    return out;
}

}  // namespace btf
