#include "acquisition/plate_alignment.h"

#include <tbb/parallel_for.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "simulator/random.h"

namespace btf {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

constexpr int kParams = 10;  // pose (rotation, translation), illumination (3), offset
using Vec = Eigen::Matrix<double, kParams, 1>;
using Mat = Eigen::Matrix<double, kParams, kParams>;

Matrix3d skew(const Vector3d& v) {
    Matrix3d s;
    s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    return s;
}

/// The print's albedo, bilinear between its texel centres (0 off the plate), and its
/// gradient in plate millimetres.
struct Print {
    const SamplePlate& plate;
    double texel = 0;
    float at(int c, int r) const {
        if (c < 0 || r < 0 || c >= plate.albedo.width() || r >= plate.albedo.height()) return 0;
        return plate.albedo.at(c, r, 0);
    }
    double sample(double x, double y, Vector2d* grad) const {
        const double fx = (x - plate.extent.x0) / texel - 0.5,
                     fy = (plate.extent.y1 - y) / texel - 0.5;
        const double ix = std::floor(fx), iy = std::floor(fy);
        const double a = fx - ix, b = fy - iy;
        const int c = int(ix), r = int(iy);
        const double v00 = at(c, r), v10 = at(c + 1, r), v01 = at(c, r + 1), v11 = at(c + 1, r + 1);
        if (grad) {
            const double dfx = (1 - b) * (v10 - v00) + b * (v11 - v01);
            const double dfy = (1 - a) * (v01 - v00) + a * (v11 - v10);
            *grad = Vector2d(dfx / texel, -dfy / texel);
        }
        return (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
    }
};

struct Pixel {
    float value = 0;   // the frame's luminance
    int u = 0, v = 0;  // its place in the box (its corners' rays: the grid's cell there)
};

/// The pose and illumination being fitted.
struct State {
    Matrix3d rotation;
    Vector3d translation;
    std::array<double, 4> light{};  // c0 + c1 x/s + c2 y/s, plus an offset
};

}  // namespace

std::optional<PlateAlignment> align_plate(const Image& frame, const SamplePlate& plate,
                                          const SensorRays& lens, const PlatePose& start,
                                          const PlateAlignmentOptions& o) {
    const Intrinsics& k = lens.intrinsics();
    const int w = frame.width(), h = frame.height(), ch = std::min(frame.channels(), 3);
    if (w != k.width || h != k.height || plate.albedo.width() == 0) return std::nullopt;
    const Print print{plate, (plate.extent.x1 - plate.extent.x0) / plate.albedo.width()};
    const double scale = 0.5 * (plate.extent.x1 - plate.extent.x0);
    // Where a normalised ray (x, y, 1) meets the plate at a pose, in plate millimetres.
    auto hit = [](const Matrix3d& r, const Vector3d& t, const Vector3d& d, Vector3d* x0) {
        const Vector3d n = r.col(2);
        const double nd = n.dot(d);
        if (x0) *x0 = Vector3d::Zero();
        if (std::abs(nd) < 1e-12) return Vector2d(1e9, 1e9);
        const Vector3d x = (n.dot(t) / nd) * d;
        if (x0) *x0 = x;
        return Vector2d((r.transpose() * (x - t)).head<2>());
    };

    // 1. The plate's bounding box in the frame at the start pose.
    double u0 = w, v0 = h, u1 = -1, v1 = -1;
    const PlateRect& e = plate.extent;
    for (int i = 0; i <= 16; ++i)
        for (int side = 0; side < 4; ++side) {
            const double f = i / 16.0;
            const Vector3d p = side == 0   ? Vector3d(e.x0 + f * (e.x1 - e.x0), e.y0, 0)
                               : side == 1 ? Vector3d(e.x0 + f * (e.x1 - e.x0), e.y1, 0)
                               : side == 2 ? Vector3d(e.x0, e.y0 + f * (e.y1 - e.y0), 0)
                                           : Vector3d(e.x1, e.y0 + f * (e.y1 - e.y0), 0);
            const Vector2d q = project(k, start, p);
            u0 = std::min(u0, q.x());
            u1 = std::max(u1, q.x());
            v0 = std::min(v0, q.y());
            v1 = std::max(v1, q.y());
        }
    const int bx0 = std::max(0, int(std::floor(u0)) - 3),
              by0 = std::max(0, int(std::floor(v0)) - 3);
    const int bx1 = std::min(w - 1, int(std::ceil(u1)) + 3),
              by1 = std::min(h - 1, int(std::ceil(v1)) + 3);
    if (bx1 - bx0 < 8 || by1 - by0 < 8) return std::nullopt;
    const int bw = bx1 - bx0 + 1, bh = by1 - by0 + 1;

    // 2. The rays through the box's pixels (the lens' grid, bilinear between corners).
    auto ray_at = [&](double su, double sv) {
        const Vector2d r = lens.at(su, sv);
        return Vector3d(r.x(), r.y(), 1);
    };
    PlateRect window = plate.window.value_or(PlateRect{1e9, 1e9, -1e9, -1e9});
    window = {window.x0 - o.window_margin_mm, window.y0 - o.window_margin_mm,
              window.x1 + o.window_margin_mm, window.y1 + o.window_margin_mm};
    // The print at each pixel centre: pixels with an edge of the print within 2 pixels are
    // fitted (the flat paper and ink between say nothing of the pose); and whether the centre
    // sees the window.
    cv::Mat print_at(bh, bw, CV_32FC1), in_window(bh, bw, CV_8UC1);
    for (int j = 0; j < bh; ++j)
        for (int i = 0; i < bw; ++i) {
            const Vector2d p =
                hit(start.rotation, start.translation, ray_at(bx0 + i, by0 + j), nullptr);
            print_at.at<float>(j, i) = plate.albedo_at(p.x(), p.y());
            in_window.at<uint8_t>(j, i) = window.contains(p.x(), p.y());
        }
    cv::Mat hi, lo;
    const cv::Mat box = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(5, 5));
    cv::dilate(print_at, hi, box);
    cv::erode(print_at, lo, box);
    // The sub-sample grid: at most one print texel apart on the plate in either direction.
    auto step_mm = [&](double du, double dv) {
        const double uc = 0.5 * (u0 + u1), vc = 0.5 * (v0 + v1);
        return (hit(start.rotation, start.translation, ray_at(uc, vc), nullptr) -
                hit(start.rotation, start.translation, ray_at(uc + du, vc + dv), nullptr))
            .norm();
    };
    const int nu = std::clamp(int(std::ceil(step_mm(1, 0) / print.texel)), 2, 16);
    const int nv = std::clamp(int(std::ceil(step_mm(0, 1) / print.texel)), 2, 16);
    auto luminance = [&](int x, int y) {
        const float* px =
            frame.data() + (size_t(y) * size_t(w) + size_t(x)) * size_t(frame.channels());
        float sum = 0;
        for (int c = 0; c < ch; ++c) sum += px[c];
        return sum / float(ch);
    };
    const int per_pixel = nu * nv;
    // A pixel's sub-sample rays: bilinear between its corners' (the grid's cell).
    auto cell_ray = [&](const Pixel& p, double a, double b) {
        const int cu = bx0 + p.u, cv = by0 + p.v;
        return Vector2d((1 - b) * ((1 - a) * lens.corner(cu, cv) + a * lens.corner(cu + 1, cv)) +
                        b * ((1 - a) * lens.corner(cu, cv + 1) + a * lens.corner(cu + 1, cv + 1)));
    };
    std::vector<std::array<double, 2>> offsets;  // (a, b) of each sub-sample in its pixel
    for (int b = 0; b < nv; ++b)
        for (int a = 0; a < nu; ++a) offsets.push_back({(a + 0.5) / nu, (b + 0.5) / nv});
    auto is_edge = [&](int i, int j) { return hi.at<float>(j, i) - lo.at<float>(j, i) >= 0.05f; };
    // The fit's work is bounded: past `max_samples` print samples per step, a fixed
    // pseudo-random 1 in k of the edge pixels is fitted (by a hash of the pixel's place: k
    // can be any whole number, and the subset is spread over every edge). Square on, the
    // tilt is measured to a few thousandths of a degree from every edge pixel, well below
    // the calibration's own bias; a fifth of them costs a fifth and moves the view by a few
    // hundredths of a degree at most.
    size_t candidates = 0;
    for (int j = 0; j < bh; ++j)
        for (int i = 0; i < bw; ++i) candidates += is_edge(i, j) && !in_window.at<uint8_t>(j, i);
    const uint64_t one_in = uint64_t(
        std::max(1.0, std::ceil(double(candidates) * per_pixel / std::max(1, o.max_samples))));
    std::vector<Pixel> pixels;
    std::vector<Vector2d> rays;     // each pixel's sub-sample rays (x, y, 1), per_pixel apiece
    std::vector<Vector2d> centres;  // and the ray through its centre
    std::vector<Vector2d> mine(static_cast<size_t>(per_pixel));
    for (int j = 0; j < bh; ++j)
        for (int i = 0; i < bw; ++i) {
            if (!is_edge(i, j) || in_window.at<uint8_t>(j, i)) continue;
            if (one_in > 1 && hash_combine(mix64(uint64_t(bx0 + i)), uint64_t(by0 + j)) % one_in)
                continue;
            const Pixel p{luminance(bx0 + i, by0 + j), i, j};
            // Pixels that see the window (or come within the margin) are left out.
            bool clear = true;
            for (size_t q = 0; q < offsets.size() && clear; ++q) {
                mine[q] = cell_ray(p, offsets[q][0], offsets[q][1]);
                const Vector2d x = hit(start.rotation, start.translation,
                                       Vector3d(mine[q].x(), mine[q].y(), 1), nullptr);
                clear = !window.contains(x.x(), x.y());
            }
            if (!clear) continue;
            pixels.push_back(p);
            rays.insert(rays.end(), mine.begin(), mine.end());
            centres.push_back(cell_ray(p, 0.5, 0.5));
        }
    if (pixels.size() < 200) return std::nullopt;

    // 3. Gauss-Newton, in chunks summed in a fixed order (deterministic). Least squares over
    // every edge pixel first; then the pixels the fit leaves far off (a marker painted over
    // or scratched, a speck) are dropped and it is solved again. (Huber weights would do the
    // same but converge slowly along the weak direction, the tilt square on.)
    const size_t chunks = 64, per_chunk = (pixels.size() + chunks - 1) / chunks;
    struct Sums {
        Mat jtj = Mat::Zero();
        Vec jtr = Vec::Zero();
        double cost = 0, used = 0;
    };
    std::vector<uint8_t> used(pixels.size(), 1);
    // The residuals of every pixel at a state (into `residual`), their cost over the used
    // pixels and the normal equations.
    auto evaluate = [&](const State& st, std::vector<double>& residual) {
        std::vector<Sums> part(chunks);
        tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
            Sums& acc = part[c];
            const Vector3d n = st.rotation.col(2);
            const Matrix3d rt = st.rotation.transpose();
            const double nt = n.dot(st.translation);
            const Eigen::RowVector2d slope(st.light[1] / scale, st.light[2] / scale);
            for (size_t i = c * per_chunk; i < std::min(pixels.size(), (c + 1) * per_chunk); ++i) {
                const Pixel& p = pixels[i];
                const bool jacobian = used[i];
                double model = 0;
                Eigen::Matrix<double, 1, kParams> jac = Eigen::Matrix<double, 1, kParams>::Zero();
                Eigen::RowVector2d dmodel_dx = Eigen::RowVector2d::Zero();
                const Vector2d* ray = &rays[i * size_t(per_pixel)];
                for (int q = 0; q < per_pixel; ++q) {
                    const Vector3d d(ray[q].x(), ray[q].y(), 1);
                    const double lambda = nt / n.dot(d);
                    const Vector2d x = (rt * (lambda * d - st.translation)).head<2>();
                    Vector2d grad = Vector2d::Zero();
                    const double rho = print.sample(x.x(), x.y(), jacobian ? &grad : nullptr);
                    const double xs = x.x() / scale, ys = x.y() / scale;
                    const double g = st.light[0] + st.light[1] * xs + st.light[2] * ys;
                    model += rho * g;
                    if (!jacobian) continue;
                    jac(6) += rho;
                    jac(7) += rho * xs;
                    jac(8) += rho * ys;
                    // d(rho g)/dx: the print's edges, and the illumination's slope.
                    dmodel_dx += g * grad.transpose() + rho * slope;
                }
                if (jacobian) {
                    // The hit point's motion for a small turn w and shift dt of the plate in
                    // the camera frame, dX = -P (dt - [X0]x w) with P projecting along the
                    // ray, taken at the pixel's centre (it varies little across a pixel).
                    const Vector3d d(centres[i].x(), centres[i].y(), 1);
                    const Vector3d x0 = (nt / n.dot(d)) * d;
                    const Matrix3d proj = Matrix3d::Identity() - d * n.transpose() / n.dot(d);
                    const Eigen::Matrix<double, 2, 3> rp = (rt * proj).topRows<2>();
                    jac.segment<3>(0) = dmodel_dx * rp * skew(x0);
                    jac.segment<3>(3) = -dmodel_dx * rp;
                }
                model = model / per_pixel + st.light[3];
                const double res = double(p.value) - model;
                residual[i] = res;
                if (!used[i]) continue;
                acc.cost += 0.5 * res * res;
                acc.used += 1;
                jac.segment<9>(0) /= per_pixel;
                jac(9) = 1;
                acc.jtj += jac.transpose() * jac;
                acc.jtr += jac.transpose() * res;
            }
        });
        Sums t;
        for (const Sums& q : part) {
            t.jtj += q.jtj;
            t.jtr += q.jtr;
            t.cost += q.cost;
            t.used += q.used;
        }
        return t;
    };
    auto apply = [](const State& st, const Vec& d) {
        State next = st;
        const Vector3d wv = d.segment<3>(0);
        const Matrix3d turn = wv.norm() > 0
                                  ? Eigen::AngleAxisd(wv.norm(), wv.normalized()).toRotationMatrix()
                                  : Matrix3d::Identity();
        next.rotation = turn * st.rotation;
        next.translation = turn * st.translation + d.segment<3>(3);
        for (int i = 0; i < 4; ++i) next.light[size_t(i)] = st.light[size_t(i)] + d(6 + i);
        return next;
    };

    State s{start.rotation, start.translation, {1, 0, 0, 0}};
    PlateAlignment out;
    // The state's residuals and normal equations, and a trial step's.
    std::vector<double> residual(pixels.size()), trial(pixels.size());
    Sums t = evaluate(s, residual);
    // The illumination first: the model is linear in it, so with the pose held one step
    // solves it.
    {
        const Eigen::Vector4d step =
            t.jtj.bottomRightCorner<4, 4>().ldlt().solve(Eigen::Vector4d(t.jtr.tail<4>()));
        for (int i = 0; i < 4; ++i) s.light[size_t(i)] += step(i);
        if (!(s.light[0] > 0)) return std::nullopt;
        t = evaluate(s, residual);
    }
    auto solve = [&](int iterations) {
        for (int it = 0; it < iterations; ++it) {
            const Vec step = t.jtj.ldlt().solve(t.jtr);
            if (!step.allFinite()) return false;
            // The step, halved until the cost falls (the normal equations at the new state
            // come with the test).
            double f = 1;
            bool better = false;
            for (int tries = 0; tries < 6 && !better; ++tries, f *= 0.5) {
                const State next = apply(s, f * step);
                const Sums tn = evaluate(next, trial);
                if (tn.cost <= t.cost) {
                    better = true;
                    s = next;
                    t = tn;
                    residual.swap(trial);
                }
            }
            if (!better) break;  // at the bottom, to the residual's precision
            ++out.iterations;
            f *= 2;
            // Steps below 0.002 deg and 10 micrometres: done (a fraction of the view's 1 sigma).
            if (f * step.segment<3>(0).norm() < 3.5e-5 && f * step.segment<3>(3).norm() < 1e-2)
                break;
        }
        return true;
    };
    if (!solve(o.max_iterations)) return std::nullopt;
    {
        std::vector<double> a(residual.size());
        for (size_t i = 0; i < a.size(); ++i) a[i] = std::abs(residual[i]);
        auto mid = a.begin() + std::ptrdiff_t(a.size() / 2);
        std::nth_element(a.begin(), mid, a.end());
        // Far off: beyond 6 sigma of the residuals' spread and a tenth of the paper's albedo
        // (the print's edges fit to a few hundredths).
        const double cut = std::max(6 * 1.4826 * *mid, 0.1 * s.light[0]);
        for (size_t i = 0; i < used.size(); ++i) used[i] = std::abs(residual[i]) <= cut;
        t = evaluate(s, residual);
    }
    if (!solve(4)) return std::nullopt;  // from the solution: a step or two
    // The covariance at the solution, from the normal equations and the residual variance.
    const Sums& last = t;
    const double cost = last.cost;
    const double variance = 2 * cost / std::max(1.0, last.used - kParams);
    const Mat cov = variance * last.jtj.inverse();
    if (!cov.allFinite() || !(s.light[0] > 0)) return std::nullopt;
    // The camera centre in the plate frame moves by -R^T dt.
    const Matrix3d cc = s.rotation.transpose() * cov.block<3, 3>(3, 3) * s.rotation;
    const Vector3d centre = -s.rotation.transpose() * s.translation;
    const Vector3d axis = centre.normalized();
    const Vector3d e1 = axis.unitOrthogonal(), e2 = axis.cross(e1);
    Eigen::Matrix<double, 3, 2> basis;
    basis << e1, e2;
    const Eigen::Matrix2d c2 = basis.transpose() * cc * basis / centre.squaredNorm();
    const double largest =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(c2).eigenvalues().maxCoeff();
    out.rotation = s.rotation;
    out.translation = s.translation;
    out.pixels = int(last.used);
    out.view_sigma_deg = std::sqrt(std::max(0.0, largest)) * 180.0 / std::numbers::pi;
    out.residual_rms = std::sqrt(2 * cost / std::max(1.0, last.used)) / s.light[0];
    return out;
}

}  // namespace btf
