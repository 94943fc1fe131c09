// synthesis_bench: Synthesizer::render at random directions over the sampled cap of the
// default 777 = 37 × 21 sampling, 256² RGB, with the ring interpolation (the default for
// ring samplings) against the synthesis before it (triangulation weights, contraction
// without the clamp at zero: the old render's steps, rebuilt here), frames interleaved in
// the same run; at ranks (12, 8), (27, 17), (12, 8) with a pixel rank of 64 and (37, 21, 64)
// (what --ranks auto picks on the default pipeline). Prints the
// median wall ms/frame of each and their ratio (new / old).
#include <cstdio>
#include <random>
#include <vector>

#include <tbb/parallel_for.h>

#include "bench/bench_timing.h"
#include "core/sampling.h"
#include "fitting/block_kernels.h"
#include "fitting/synthesis.h"

using namespace btf;
using namespace btf::bench;

namespace {

// A model with random orthonormal factors and a random basis: synthesis cost does not
// depend on the values.
TensorTexture random_model(const Sampling& s, int size, int rv, int rl, int rp) {
    TensorTexture tt;
    tt.width = tt.height = size;
    tt.channels = 3;
    tt.channel_layout = "RGB";
    for (const SampleDirection& d : s.views) tt.views.push_back(d.direction);
    for (const SampleDirection& d : s.lights) tt.lights.push_back(d.direction);
    TuckerModel& t = tt.tucker;
    t.views = int(tt.views.size());
    t.lights = int(tt.lights.size());
    t.pixels = tt.pixels();
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    auto orthonormal = [&](int rows, int cols) {
        Eigen::MatrixXf m(rows, cols);
        for (int i = 0; i < m.size(); ++i) m.data()[i] = u(rng);
        return Eigen::MatrixXf(Eigen::HouseholderQR<Eigen::MatrixXf>(m).householderQ() *
                               Eigen::MatrixXf::Identity(rows, cols));
    };
    t.U_view = orthonormal(t.views, rv);
    t.U_light = orthonormal(t.lights, rl);
    const size_t images = rp > 0 ? size_t(rp) : size_t(rv * rl);
    FloatBuffer& b = rp > 0 ? t.U_pixel : t.basis;
    b = FloatBuffer(images * t.pixels);
    for (size_t i = 0; i < b.size(); ++i) b.data()[i] = u(rng);
    if (rp > 0) {
        t.Z = Eigen::MatrixXf(rp, rv * rl);
        for (int i = 0; i < t.Z.size(); ++i) t.Z.data()[i] = u(rng);
    }
    return tt;
}

// The synthesis before the ring interpolation: barycentric rows, one contraction pass.
void old_render(const TensorTexture& m, const SphericalTriangulation& vt,
                const SphericalTriangulation& lt, const Direction& view, const Direction& light,
                float* out) {
    const TuckerModel& t = m.tucker;
    auto row = [](const Eigen::MatrixXf& U, const InterpolationWeights& w) {
        Eigen::VectorXf r = Eigen::VectorXf::Zero(U.cols());
        for (int k = 0; k < w.count; ++k)
            r += float(w.weight[size_t(k)]) * U.row(w.index[size_t(k)]).transpose();
        return r;
    };
    const Eigen::VectorXf a = row(t.U_view, vt.weights(view)),
                          b = row(t.U_light, lt.weights(light));
    std::vector<float> c = t.coefficients(a.data(), b.data());
    if (t.pixel_truncated()) {
        const Eigen::VectorXf cz =
            t.Z * Eigen::Map<const Eigen::VectorXf>(c.data(), long(c.size()));
        c.assign(cz.data(), cz.data() + cz.size());
    }
    const float* images = t.pixel_truncated() ? t.U_pixel.data() : t.basis.data();
    constexpr size_t kChunk = 16384;
    const size_t P = t.pixels, chunks = (P + kChunk - 1) / kChunk;
    tbb::parallel_for(size_t(0), chunks, [&](size_t i) {
        const size_t begin = i * kChunk, len = std::min(kChunk, P - begin);
        combine_rows(c.data(), int(c.size()), images + begin, P, out + begin, len);
    });
}

}  // namespace

int main() {
    const Sampling sampling = load_sampling("tensortextures-777");
    struct Case {
        int rv, rl, rp;
    };
    for (const Case c : {Case{12, 8, 0}, Case{27, 17, 0}, Case{12, 8, 64}, Case{37, 21, 64}}) {
        const TensorTexture tt = random_model(sampling, 256, c.rv, c.rl, c.rp);
        const Synthesizer rings(tt);
        const SphericalTriangulation vt(tt.views), lt(tt.lights);
        std::mt19937 rng(5);
        std::uniform_real_distribution<double> theta(0, 75), phi(0, 360);
        std::vector<float> out(tt.pixels());
        std::vector<double> t_rings, t_triangles;
        for (int i = 0; i < 200; ++i) {
            const Direction v = Direction::from_spherical(Degrees(theta(rng)), Degrees(phi(rng)));
            const Direction l = Direction::from_spherical(Degrees(theta(rng)), Degrees(phi(rng)));
            auto t0 = Clock::now();
            rings.render(v, l, out.data());
            t_rings.push_back(seconds_since(t0));
            t0 = Clock::now();
            old_render(tt, vt, lt, v, l, out.data());
            t_triangles.push_back(seconds_since(t0));
        }
        const double a = median(t_rings) * 1e3, b = median(t_triangles) * 1e3;
        std::printf(
            "synthesis 256^2 RGB, ranks (%d,%d,%d): rings + clamp median %.3f ms/frame, "
            "before (triangulation) %.3f ms/frame, ratio %.3f\n",
            c.rv, c.rl, c.rp, a, b, a / b);
    }
}
