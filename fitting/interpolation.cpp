#include "fitting/interpolation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "core/error.h"

namespace btf {

namespace {

using Vec3 = std::array<double, 3>;

Vec3 vec(const Direction& d) {
    return {d.x(), d.y(), d.z()};
}
double dot3(const Vec3& a, const Vec3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
Vec3 cross3(const Vec3& a, const Vec3& b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

struct Circle {
    double x, y, r2;
};

Circle circumcircle(const std::array<double, 2>& a, const std::array<double, 2>& b,
                    const std::array<double, 2>& c) {
    const double d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]));
    const double a2 = a[0] * a[0] + a[1] * a[1], b2 = b[0] * b[0] + b[1] * b[1],
                 c2 = c[0] * c[0] + c[1] * c[1];
    const double x = (a2 * (b[1] - c[1]) + b2 * (c[1] - a[1]) + c2 * (a[1] - b[1])) / d;
    const double y = (a2 * (c[0] - b[0]) + b2 * (a[0] - c[0]) + c2 * (b[0] - a[0])) / d;
    return {x, y, (a[0] - x) * (a[0] - x) + (a[1] - y) * (a[1] - y)};
}

double orient(const std::array<double, 2>& a, const std::array<double, 2>& b,
              const std::array<double, 2>& c) {
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
}

}  // namespace

void InterpolationWeights::add(int i, double w) {
    for (int k = 0; k < count; ++k)
        if (index[size_t(k)] == i) {
            weight[size_t(k)] += w;
            return;
        }
    if (count == kCapacity) throw Error("interpolation: more samples than weights can hold");
    index[size_t(count)] = i;
    weight[size_t(count)] = w;
    ++count;
}

void InterpolationWeights::prune() {
    int kept = 0;
    for (int k = 0; k < count; ++k)
        if (weight[size_t(k)] != 0) {
            index[size_t(kept)] = index[size_t(k)];
            weight[size_t(kept)] = weight[size_t(k)];
            ++kept;
        }
    count = kept;
}

std::vector<std::array<int, 3>> delaunay_2d(const std::vector<std::array<double, 2>>& input) {
    const int n = int(input.size());
    if (n < 3) return {};
    std::vector<std::array<double, 2>> pts = input;
    double lo_x = pts[0][0], hi_x = lo_x, lo_y = pts[0][1], hi_y = lo_y;
    for (const auto& p : pts) {
        lo_x = std::min(lo_x, p[0]), hi_x = std::max(hi_x, p[0]);
        lo_y = std::min(lo_y, p[1]), hi_y = std::max(hi_y, p[1]);
    }
    const double span = std::max({hi_x - lo_x, hi_y - lo_y, 1e-9});
    const double cx = 0.5 * (lo_x + hi_x), cy = 0.5 * (lo_y + hi_y);
    // A super-triangle far away, so that its circumcircles do not hide hull edges.
    const double far = 1e4 * span;
    pts.push_back({cx - far, cy - far});
    pts.push_back({cx + far, cy - far});
    pts.push_back({cx, cy + far});

    struct Tri {
        std::array<int, 3> v;
        Circle c;
    };
    auto make = [&](int a, int b, int c) {
        if (orient(pts[a], pts[b], pts[c]) < 0) std::swap(b, c);
        return Tri{{a, b, c}, circumcircle(pts[a], pts[b], pts[c])};
    };
    std::vector<Tri> tris = {make(n, n + 1, n + 2)};
    for (int i = 0; i < n; ++i) {
        const auto& p = pts[i];
        std::map<std::pair<int, int>, int> edges;  // cavity edges and how often they occur
        std::vector<Tri> keep;
        keep.reserve(tris.size() + 2);
        for (const Tri& t : tris) {
            const double dx = p[0] - t.c.x, dy = p[1] - t.c.y;
            // Strictly inside (cocircular points keep the existing triangle).
            if (dx * dx + dy * dy < t.c.r2 * (1 - 1e-12)) {
                for (int e = 0; e < 3; ++e) {
                    int a = t.v[e], b = t.v[(e + 1) % 3];
                    ++edges[{std::min(a, b), std::max(a, b)}];
                }
            } else {
                keep.push_back(t);
            }
        }
        for (const auto& [e, count] : edges)
            if (count == 1) keep.push_back(make(e.first, e.second, i));
        tris = std::move(keep);
    }
    std::vector<std::array<int, 3>> out;
    for (const Tri& t : tris)
        if (t.v[0] < n && t.v[1] < n && t.v[2] < n &&
            std::abs(orient(pts[t.v[0]], pts[t.v[1]], pts[t.v[2]])) > 1e-14 * span * span)
            out.push_back(t.v);
    return out;
}

SphericalTriangulation::SphericalTriangulation(std::vector<Direction> samples)
    : samples_(std::move(samples)) {
    const int n = int(samples_.size());
    if (n == 0) throw InputError("", "no sample directions to interpolate between");
    for (int i = 0; i < n; ++i) {
        if (samples_[i].z() < -1e-12)
            throw InputError("", fmt::format("sample direction {} ({}) is below the horizon", i,
                                             samples_[i].to_string()));
        for (int j = 0; j < i; ++j)
            if (samples_[i].angle_to(samples_[j]).value < 1e-9)
                throw InputError("", fmt::format("sample directions {} and {} coincide ({})", j, i,
                                                 samples_[i].to_string()));
    }
    // Azimuthal equidistant projection about +z: distances from the normal are kept, so
    // rings stay rings and the triangulation follows the sphere's metric near the cap.
    std::vector<std::array<double, 2>> plane(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double t = samples_[i].theta().value, p = samples_[i].phi().value;
        plane[size_t(i)] = {t * std::cos(p), t * std::sin(p)};
    }
    triangles_ = delaunay_2d(plane);

    std::map<std::pair<int, int>, int> edge_count;
    for (const auto& t : triangles_) {
        const Vec3 a = vec(samples_[t[0]]), b = vec(samples_[t[1]]), c = vec(samples_[t[2]]);
        // Inverse of the matrix with columns a, b, c: rows are (b×c, c×a, a×b) / det.
        const Vec3 r0 = cross3(b, c), r1 = cross3(c, a), r2 = cross3(a, b);
        const double det = dot3(a, r0);
        inverse_.push_back({r0[0] / det, r0[1] / det, r0[2] / det, r1[0] / det, r1[1] / det,
                            r1[2] / det, r2[0] / det, r2[1] / det, r2[2] / det});
        for (int e = 0; e < 3; ++e) {
            const int u = t[e], v = t[(e + 1) % 3];
            ++edge_count[{std::min(u, v), std::max(u, v)}];
        }
    }
    for (const auto& [e, count] : edge_count)
        if (count == 1) boundary_.push_back({e.first, e.second});
    if (triangles_.empty() && n == 2) boundary_.push_back({0, 1});
}

InterpolationWeights SphericalTriangulation::weights(const Direction& d) const {
    const Vec3 x = vec(d);
    int best = -1;
    double best_min = -std::numeric_limits<double>::infinity();
    std::array<double, 3> best_l{};
    for (size_t t = 0; t < triangles_.size(); ++t) {
        const auto& m = inverse_[t];
        std::array<double, 3> l = {m[0] * x[0] + m[1] * x[1] + m[2] * x[2],
                                   m[3] * x[0] + m[4] * x[1] + m[5] * x[2],
                                   m[6] * x[0] + m[7] * x[1] + m[8] * x[2]};
        const double sum = l[0] + l[1] + l[2];
        if (sum <= 0) continue;  // the triangle's cone on the far side
        const double lo = std::min({l[0], l[1], l[2]}) / sum;
        if (lo > best_min) best_min = lo, best = int(t), best_l = l;
    }
    if (best >= 0 && best_min >= -1e-12) {
        InterpolationWeights w;
        const double sum = best_l[0] + best_l[1] + best_l[2];
        w.count = 3;
        for (int k = 0; k < 3; ++k) {
            w.index[k] = triangles_[size_t(best)][k];
            w.weight[k] = std::max(best_l[k], 0.0) / sum;
        }
        return w;
    }
    return nearest_on_boundary(d);
}

InterpolationWeights SphericalTriangulation::nearest_on_boundary(const Direction& d) const {
    const Vec3 x = vec(d);
    InterpolationWeights best;
    double best_cos = -2;
    auto consider = [&](int i, int j, double wi, double wj, const Vec3& q) {
        const double len = std::sqrt(dot3(q, q));
        const double c = len > 0 ? dot3(q, x) / len : -2;
        if (c > best_cos) {
            best_cos = c;
            best = {};
            best.count = j < 0 ? 1 : 2;
            best.index = {i, std::max(j, 0), 0};
            best.weight = {wi, j < 0 ? 0 : wj, 0};
        }
    };
    // The nearest sample, which also covers sets with no triangles or edges.
    for (int i = 0; i < int(samples_.size()); ++i) consider(i, -1, 1, 0, vec(samples_[i]));
    for (const auto& e : boundary_) {
        const Vec3 a = vec(samples_[e[0]]), b = vec(samples_[e[1]]);
        // Project x onto the plane of the great circle through a and b: q = α a + β b.
        const double ab = dot3(a, b), xa = dot3(x, a), xb = dot3(x, b);
        const double det = 1 - ab * ab;
        if (det < 1e-15) continue;
        const double alpha = (xa - ab * xb) / det, beta = (xb - ab * xa) / det;
        if (alpha < 0 || beta < 0) continue;  // nearest point is an endpoint, covered above
        const Vec3 q = {alpha * a[0] + beta * b[0], alpha * a[1] + beta * b[1],
                        alpha * a[2] + beta * b[2]};
        consider(e[0], e[1], alpha / (alpha + beta), beta / (alpha + beta), q);
    }
    return best;
}

std::string interpolation_scheme_name(InterpolationScheme s) {
    switch (s) {
        case InterpolationScheme::Auto:
            return "auto";
        case InterpolationScheme::Rings:
            return "rings";
        case InterpolationScheme::Triangulation:
            return "triangulation";
        case InterpolationScheme::RingsLinear:
            return "rings-linear";
    }
    return "auto";
}

InterpolationScheme parse_interpolation_scheme(const std::string& text, const std::string& option) {
    for (auto s : {InterpolationScheme::Auto, InterpolationScheme::Rings,
                   InterpolationScheme::Triangulation, InterpolationScheme::RingsLinear})
        if (text == interpolation_scheme_name(s)) return s;
    throw InputError(
        option, fmt::format("'{}' is not one of auto, rings, rings-linear, triangulation", text));
}

DirectionInterpolator::DirectionInterpolator(std::vector<Direction> samples,
                                             InterpolationScheme scheme)
    : triangulation_(std::move(samples)) {
    const bool linear = scheme == InterpolationScheme::RingsLinear;
    if (scheme != InterpolationScheme::Triangulation)
        rings_ = RingInterpolation::from_samples(
            triangulation_.samples(),
            linear ? RingInterpolation::Order::Linear : RingInterpolation::Order::Cubic);
    if ((scheme == InterpolationScheme::Rings || linear) && !rings_)
        throw InputError("interpolation",
                         "the sample directions are not rings of constant theta (each ring off "
                         "the pole needs 3 or more samples)");
    scheme_ = !rings_  ? InterpolationScheme::Triangulation
              : linear ? InterpolationScheme::RingsLinear
                       : InterpolationScheme::Rings;
}

}  // namespace btf
