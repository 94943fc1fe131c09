#include "fitting/ring_interpolation.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace btf {

namespace {

constexpr double kTwoPi = 2 * std::numbers::pi;
constexpr double kRingTolerance = 1e-5;  // radians of θ within which samples share a ring
constexpr int kMaxMeanPole = 28;         // samples of the first two rings, for a missing pole
constexpr double kSnap = 1e-9;           // radians from a node taken as on it

}  // namespace

std::array<double, 4> lagrange_weights(const std::array<double, 4>& x, int n, double at) {
    std::array<double, 4> w{};
    for (int i = 0; i < n; ++i) {
        double l = 1;
        for (int j = 0; j < n; ++j)
            if (j != i) l *= (at - x[size_t(j)]) / (x[size_t(i)] - x[size_t(j)]);
        w[size_t(i)] = l;
    }
    return w;
}

std::optional<RingInterpolation> RingInterpolation::from_samples(
    const std::vector<Direction>& samples, Order order) {
    std::vector<int> sorted(samples.size());
    for (size_t i = 0; i < sorted.size(); ++i) sorted[i] = int(i);
    std::stable_sort(sorted.begin(), sorted.end(), [&](int a, int b) {
        return samples[size_t(a)].theta().value < samples[size_t(b)].theta().value;
    });
    RingInterpolation r;
    r.order_ = order;
    for (int i : sorted) {
        const double theta = samples[size_t(i)].theta().value;
        if (r.rings_.empty() || theta - r.rings_.back().theta > kRingTolerance)
            r.rings_.push_back({theta, {}, {}});
        r.rings_.back().index.push_back(i);
    }
    if (r.rings_.empty()) return std::nullopt;
    const bool pole = r.rings_[0].theta < kRingTolerance;
    if (pole && r.rings_[0].index.size() != 1) return std::nullopt;
    if (pole && r.rings_.size() < 2) return std::nullopt;
    for (size_t k = pole ? 1 : 0; k < r.rings_.size(); ++k) {
        Ring& ring = r.rings_[k];
        if (ring.index.size() < 3) return std::nullopt;
        std::sort(ring.index.begin(), ring.index.end(), [&](int a, int b) {
            return samples[size_t(a)].phi().value < samples[size_t(b)].phi().value;
        });
        for (int i : ring.index) ring.phi.push_back(samples[size_t(i)].phi().value);
        for (size_t j = 1; j < ring.phi.size(); ++j)
            if (ring.phi[j] - ring.phi[j - 1] < 1e-9) return std::nullopt;
        if (ring.phi.back() - ring.phi.front() > kTwoPi - 1e-9) return std::nullopt;
    }
    if (pole) {
        r.rings_[0].theta = 0;
        r.rings_[0].phi = {0};
        r.nodes_ = {{-r.rings_[1].theta, 1, NodeKind::Mirrored}, {0, 0, NodeKind::Pole}};
        for (int k = 1; k < int(r.rings_.size()); ++k)
            r.nodes_.push_back({r.rings_[size_t(k)].theta, k, NodeKind::Ring});
    } else {
        const size_t pole_samples =
            r.rings_[0].index.size() + (r.rings_.size() > 1 ? r.rings_[1].index.size() : 0);
        if (pole_samples > size_t(kMaxMeanPole)) return std::nullopt;
        r.nodes_ = {{-r.rings_[0].theta, 0, NodeKind::Mirrored}, {0, 0, NodeKind::MeanPole}};
        for (int k = 0; k < int(r.rings_.size()); ++k)
            r.nodes_.push_back({r.rings_[size_t(k)].theta, k, NodeKind::Ring});
    }
    return r;
}

void RingInterpolation::add_ring(const Ring& r, double phi, double scale,
                                 InterpolationWeights& w) const {
    const int m = int(r.phi.size());
    if (m == 1) {
        w.add(r.index[0], scale);
        return;
    }
    // φ into [φ_0, φ_0 + 2π), then the interval [φ_j, φ_j+1) holding it.
    double p = std::fmod(phi - r.phi[0], kTwoPi);
    if (p < 0) p += kTwoPi;
    p += r.phi[0];
    const int j = int(std::upper_bound(r.phi.begin(), r.phi.end(), p) - r.phi.begin()) - 1;
    // On a sample (to rounding): that sample alone, so the scheme is exact there.
    if (p - r.phi[size_t(j)] < kSnap) {
        w.add(r.index[size_t(j)], scale);
        return;
    }
    if (j + 1 == m ? r.phi[0] + kTwoPi - p < kSnap : r.phi[size_t(j) + 1] - p < kSnap) {
        w.add(r.index[size_t((j + 1) % m)], scale);
        return;
    }
    if (order_ == Order::Linear) {
        const double a = r.phi[size_t(j)],
                     b = j + 1 == m ? r.phi[0] + kTwoPi : r.phi[size_t(j) + 1];
        const double t = (p - a) / (b - a);
        w.add(r.index[size_t(j)], scale * (1 - t));
        w.add(r.index[size_t((j + 1) % m)], scale * t);
        return;
    }
    std::array<double, 4> x{};
    std::array<int, 4> id{};
    for (int k = 0; k < 4; ++k) {
        const int n = j - 1 + k;                // may run one past either end
        const int wrapped = ((n % m) + m) % m;  // the sample it is
        const int turns = (n - wrapped) / m;    // whole turns added to its azimuth
        x[size_t(k)] = r.phi[size_t(wrapped)] + kTwoPi * turns;
        id[size_t(k)] = r.index[size_t(wrapped)];
    }
    const auto l = lagrange_weights(x, 4, p);
    for (int k = 0; k < 4; ++k) w.add(id[size_t(k)], scale * l[size_t(k)]);
}

void RingInterpolation::add_node(const Node& n, double phi, double scale,
                                 InterpolationWeights& w) const {
    switch (n.kind) {
        case NodeKind::Ring:
            add_ring(rings_[size_t(n.ring)], phi, scale, w);
            break;
        case NodeKind::Mirrored:
            add_ring(rings_[size_t(n.ring)], phi + std::numbers::pi, scale, w);
            break;
        case NodeKind::Pole:
            w.add(rings_[0].index[0], scale);
            break;
        case NodeKind::MeanPole: {
            // No pole sample: the rings' means are even in θ near the pole, so the pole is
            // the first two means extrapolated in θ² (one ring: its mean).
            const Ring& first = rings_[0];
            double a = 1, b = 0;
            if (rings_.size() > 1) {
                const double t0 = first.theta * first.theta, t1 = rings_[1].theta * rings_[1].theta;
                a = t1 / (t1 - t0), b = -t0 / (t1 - t0);
                for (int i : rings_[1].index) w.add(i, scale * b / double(rings_[1].index.size()));
            }
            for (int i : first.index) w.add(i, scale * a / double(first.index.size()));
            break;
        }
    }
}

InterpolationWeights RingInterpolation::weights(const Direction& d) const {
    const double theta = d.theta().value, phi = d.phi().value;
    InterpolationWeights w;
    const int last = int(nodes_.size()) - 1;
    if (theta >= nodes_[size_t(last)].theta) {
        // Beyond the outermost ring: clamped in θ.
        add_node(nodes_[size_t(last)], phi, 1, w);
    } else {
        int k = 1;
        while (k + 1 < last && nodes_[size_t(k) + 1].theta <= theta) ++k;
        if (theta - nodes_[size_t(k)].theta < kSnap) {
            add_node(nodes_[size_t(k)], phi, 1, w);
        } else if (nodes_[size_t(k) + 1].theta - theta < kSnap) {
            add_node(nodes_[size_t(k) + 1], phi, 1, w);
        } else if (order_ == Order::Linear) {
            const double a = nodes_[size_t(k)].theta, b = nodes_[size_t(k) + 1].theta;
            const double t = (theta - a) / (b - a);
            add_node(nodes_[size_t(k)], phi, 1 - t, w);
            add_node(nodes_[size_t(k) + 1], phi, t, w);
        } else {
            // Cubic through the nodes k-1..k+2; at the last interval through k-2..k+1,
            // unless that reaches the mirrored ring (a long extrapolation with large
            // negative weights): then quadratic through k-1..k+1.
            int first = k - 1, n = 4;
            if (k + 2 > last) {
                first = k - 2;
                if (first < 1) first = k - 1, n = 3;
            }
            std::array<double, 4> x{};
            for (int q = 0; q < n; ++q) x[size_t(q)] = nodes_[size_t(first + q)].theta;
            const auto l = lagrange_weights(x, n, theta);
            for (int q = 0; q < n; ++q) add_node(nodes_[size_t(first + q)], phi, l[size_t(q)], w);
        }
    }
    w.prune();
    return w;
}

}  // namespace btf
