#include "fitting/block_kernels.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

using namespace btf;

namespace {
std::vector<float> random_values(size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<float> g;
    std::vector<float> x(n);
    for (float& v : x) v = g(rng);
    return x;
}
}  // namespace

namespace {
std::vector<KernelIsa> isas() {
    std::vector<KernelIsa> all;
    for (KernelIsa isa : {KernelIsa::Generic, KernelIsa::Avx2, KernelIsa::Avx512})
        if (kernel_isa_supported(isa)) all.push_back(isa);
    return all;
}
}  // namespace

TEST_CASE("add_gram matches a direct double sum for odd shapes and strides") {
    for (KernelIsa isa : isas())
        for (int n : {1, 2, 3, 5, 7, 12, 13, 37}) {
            for (size_t length : {size_t(1), size_t(7), size_t(8), size_t(100), size_t(1029)}) {
                // Near and far rows (far ones take the packing path).
                const size_t stride = length + (n % 2 ? 5 : 40000);
                // Only the rows' runs are random (the gaps between far rows need no values).
                std::vector<float> A(size_t(n - 1) * stride + length);
                for (int i = 0; i < n; ++i) {
                    const std::vector<float> r =
                        random_values(length, unsigned(n * 1000 + length + i));
                    std::copy(r.begin(), r.end(), A.begin() + ptrdiff_t(size_t(i) * stride));
                }
                std::vector<double> G(size_t(n) * n, 0.0);
                KernelScratch scratch;
                add_gram(A.data(), n, stride, length, G.data(), scratch, isa);
                add_gram(A.data(), n, stride, length, G.data(), scratch, isa);  // accumulates
                symmetrize_upper(G.data(), n);
                for (int i = 0; i < n; ++i)
                    for (int j = 0; j < n; ++j) {
                        double s = 0;
                        for (size_t k = 0; k < length; ++k)
                            s += double(A[i * stride + k]) * A[j * stride + k];
                        INFO(kernel_isa_name(isa)
                             << " n=" << n << " length=" << length << " i=" << i << " j=" << j);
                        REQUIRE(G[size_t(i) * n + j] ==
                                Approx(2 * s).margin(1e-3 * std::sqrt(double(length))));
                    }
            }
        }
}

TEST_CASE("project_rows and combine_rows match direct sums") {
    KernelScratch scratch;
    for (KernelIsa isa : isas())
        for (int m : {1, 4, 5, 6, 8, 12, 13, 17}) {
            for (int n : {1, 4, 37}) {
                for (size_t length : {size_t(3), size_t(16), size_t(130), size_t(515)}) {
                    const size_t xs = length + (m % 2 ? 3 : 40000),
                                 ys = length + (n % 2 ? 1 : 50000);
                    std::vector<float> M = random_values(size_t(m) * n, 7);
                    std::vector<float> X(size_t(n - 1) * xs + length);
                    for (int i = 0; i < n; ++i) {
                        const std::vector<float> r = random_values(length, unsigned(8 + i));
                        std::copy(r.begin(), r.end(), X.begin() + ptrdiff_t(size_t(i) * xs));
                    }
                    std::vector<float> Y(size_t(m - 1) * ys + length + 1, -99.0f);
                    project_rows(M.data(), m, n, X.data(), xs, Y.data(), ys, length, scratch, isa);
                    INFO(kernel_isa_name(isa) << " m=" << m << " n=" << n << " length=" << length);
                    for (int s = 0; s < m; ++s)
                        for (size_t k = 0; k < length; ++k) {
                            double v = 0;
                            for (int i = 0; i < n; ++i) v += double(M[s * n + i]) * X[i * xs + k];
                            REQUIRE(Y[s * ys + k] == Approx(v).margin(1e-4));
                        }
                    // Padding past each output row is left alone.
                    if (m > 1) REQUIRE(Y[length] == -99.0f);
                    std::vector<float> y(length);
                    combine_rows(M.data(), n, X.data(), xs, y.data(), length, isa);
                    for (size_t k = 0; k < length; ++k) {
                        double v = 0;
                        for (int i = 0; i < n; ++i) v += double(M[i]) * X[i * xs + k];
                        REQUIRE(y[k] == Approx(v).margin(1e-4));
                    }
                }
            }
        }
}

TEST_CASE("sum_squares is a double-accurate sum") {
    std::vector<float> x = random_values(100003, 3);
    double s = 0;
    for (float v : x) s += double(v) * v;
    for (KernelIsa isa : isas())
        CHECK(sum_squares(x.data(), x.size(), isa) == Approx(s).epsilon(1e-6));
}

TEST_CASE("max_abs is the largest magnitude and ignores NaN") {
    for (size_t n : {size_t(0), size_t(5), size_t(16), size_t(37), size_t(1000)}) {
        std::vector<float> x(n);
        for (size_t k = 0; k < n; ++k) x[k] = float(std::sin(0.37 * double(k)));
        float expect = 0;
        for (float v : x) expect = std::max(expect, std::abs(v));
        CHECK(max_abs(x.data(), n) == expect);
        if (n > 3) {
            x[n - 1] = -7.5f;  // in the scalar tail or the last vector
            x[1] = std::numeric_limits<float>::quiet_NaN();
            CHECK(max_abs(x.data(), n) == 7.5f);
        }
    }
}
