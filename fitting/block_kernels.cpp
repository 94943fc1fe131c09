#include "fitting/block_kernels.h"

#include <immintrin.h>

#include <algorithm>
#include <array>

namespace btf {

namespace {

// Gram tiles: 3 rows × 4 rows of 8-float lanes = 12 accumulators; with 3 row registers
// and memory operands for the 4 others this fits the 16 AVX2 registers.
constexpr int kGramMR = 3, kGramNR = 4;
// Rows of a segment stay in L2 while every tile pair runs over it.
constexpr size_t kGramSegment = 1024;
// Projections: 6 output rows × 16 columns = 12 accumulators.
constexpr int kProjMR = 6;
constexpr size_t kProjChunk = 128;

bool cpu_has_avx2() {
    static const bool has = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    return has;
}

__attribute__((target("avx2,fma"))) inline double hsum(__m256 v) {
    __m128 lo = _mm256_castps256_ps128(v), hi = _mm256_extractf128_ps(v, 1);
    __m256d d = _mm256_add_pd(_mm256_cvtps_pd(lo), _mm256_cvtps_pd(hi));
    __m128d s = _mm_add_pd(_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1));
    return _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
}

// One segment (length <= kGramSegment) of G += A Aᵀ, rows given by pointers (padding rows
// point at zeros).
__attribute__((target("avx2,fma"))) void gram_segment_avx2(const float* const* row, int n,
                                                           int row_tiles, int col_tiles,
                                                           size_t length, double* G) {
    const size_t vec_end = length & ~size_t(7);
    for (int I = 0; I < row_tiles; ++I) {
        const int i0 = I * kGramMR;
        const float *a0 = row[i0], *a1 = row[i0 + 1], *a2 = row[i0 + 2];
        for (int J = 0; J < col_tiles; ++J) {
            const int j0 = J * kGramNR;
            if (j0 + kGramNR - 1 < i0) continue;  // tile entirely below the diagonal
            const float *b0 = row[j0], *b1 = row[j0 + 1], *b2 = row[j0 + 2], *b3 = row[j0 + 3];
            __m256 c00 = _mm256_setzero_ps(), c01 = c00, c02 = c00, c03 = c00;
            __m256 c10 = c00, c11 = c00, c12 = c00, c13 = c00;
            __m256 c20 = c00, c21 = c00, c22 = c00, c23 = c00;
            for (size_t k = 0; k < vec_end; k += 8) {
                __m256 x0 = _mm256_loadu_ps(a0 + k), x1 = _mm256_loadu_ps(a1 + k),
                       x2 = _mm256_loadu_ps(a2 + k);
                __m256 y = _mm256_loadu_ps(b0 + k);
                c00 = _mm256_fmadd_ps(x0, y, c00);
                c10 = _mm256_fmadd_ps(x1, y, c10);
                c20 = _mm256_fmadd_ps(x2, y, c20);
                y = _mm256_loadu_ps(b1 + k);
                c01 = _mm256_fmadd_ps(x0, y, c01);
                c11 = _mm256_fmadd_ps(x1, y, c11);
                c21 = _mm256_fmadd_ps(x2, y, c21);
                y = _mm256_loadu_ps(b2 + k);
                c02 = _mm256_fmadd_ps(x0, y, c02);
                c12 = _mm256_fmadd_ps(x1, y, c12);
                c22 = _mm256_fmadd_ps(x2, y, c22);
                y = _mm256_loadu_ps(b3 + k);
                c03 = _mm256_fmadd_ps(x0, y, c03);
                c13 = _mm256_fmadd_ps(x1, y, c13);
                c23 = _mm256_fmadd_ps(x2, y, c23);
            }
            const __m256 acc[12] = {c00, c01, c02, c03, c10, c11,
                                    c12, c13, c20, c21, c22, c23};
            for (int r = 0; r < kGramMR; ++r) {
                const int i = i0 + r;
                if (i >= n) break;
                for (int c = 0; c < kGramNR; ++c) {
                    const int j = j0 + c;
                    if (j < i || j >= n) continue;
                    double s = hsum(acc[r * kGramNR + c]);
                    for (size_t k = vec_end; k < length; ++k)
                        s += double(row[i][k]) * double(row[j][k]);
                    G[size_t(i) * size_t(n) + size_t(j)] += s;
                }
            }
        }
    }
}

void gram_generic(const float* rows, int n, size_t row_stride, size_t length, double* G) {
    for (int i = 0; i < n; ++i) {
        const float* a = rows + size_t(i) * row_stride;
        for (int j = i; j < n; ++j) {
            const float* b = rows + size_t(j) * row_stride;
            double s = 0;
            for (size_t k = 0; k < length; ++k) s += double(a[k]) * double(b[k]);
            G[size_t(i) * size_t(n) + size_t(j)] += s;
        }
    }
}

__attribute__((target("avx2,fma"))) void project_avx2(const float* Mpad, int m, int n,
                                                      const float* X, size_t x_stride,
                                                      float* Y, size_t y_stride,
                                                      size_t length) {
    const int m_blocks = (m + kProjMR - 1) / kProjMR;
    for (size_t k0 = 0; k0 < length; k0 += kProjChunk) {
        const size_t kc = std::min(kProjChunk, length - k0);
        const size_t vec_end = k0 + (kc & ~size_t(15));
        for (int sb = 0; sb < m_blocks; ++sb) {
            const float* Mb = Mpad + size_t(sb) * kProjMR * size_t(n);
            for (size_t k = k0; k < vec_end; k += 16) {
                __m256 acc[kProjMR][2];
                for (auto& a : acc) a[0] = a[1] = _mm256_setzero_ps();
                for (int i = 0; i < n; ++i) {
                    const float* x = X + size_t(i) * x_stride + k;
                    __m256 x0 = _mm256_loadu_ps(x), x1 = _mm256_loadu_ps(x + 8);
                    for (int s = 0; s < kProjMR; ++s) {
                        __m256 w = _mm256_broadcast_ss(Mb + size_t(s) * size_t(n) + size_t(i));
                        acc[s][0] = _mm256_fmadd_ps(w, x0, acc[s][0]);
                        acc[s][1] = _mm256_fmadd_ps(w, x1, acc[s][1]);
                    }
                }
                for (int s = 0; s < kProjMR && sb * kProjMR + s < m; ++s) {
                    float* y = Y + size_t(sb * kProjMR + s) * y_stride + k;
                    _mm256_storeu_ps(y, acc[s][0]);
                    _mm256_storeu_ps(y + 8, acc[s][1]);
                }
            }
            for (int s = 0; s < kProjMR && sb * kProjMR + s < m; ++s) {
                const float* w = Mb + size_t(s) * size_t(n);
                float* y = Y + size_t(sb * kProjMR + s) * y_stride;
                for (size_t k = vec_end; k < k0 + kc; ++k) {
                    float v = 0;
                    for (int i = 0; i < n; ++i) v += w[i] * X[size_t(i) * x_stride + k];
                    y[k] = v;
                }
            }
        }
    }
}

void project_generic(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                     size_t y_stride, size_t length) {
    for (int s = 0; s < m; ++s) {
        float* y = Y + size_t(s) * y_stride;
        std::fill(y, y + length, 0.0f);
        for (int i = 0; i < n; ++i) {
            const float w = M[size_t(s) * size_t(n) + size_t(i)];
            const float* x = X + size_t(i) * x_stride;
            for (size_t k = 0; k < length; ++k) y[k] += w * x[k];
        }
    }
}

__attribute__((target("avx2,fma"))) void combine_avx2(const float* c, int n, const float* X,
                                                      size_t x_stride, float* y,
                                                      size_t length) {
    constexpr size_t kWidth = 64;
    const size_t vec_end = length - length % kWidth;
    for (size_t k = 0; k < vec_end; k += kWidth) {
        __m256 acc[kWidth / 8];
        for (auto& a : acc) a = _mm256_setzero_ps();
        for (int i = 0; i < n; ++i) {
            const float* x = X + size_t(i) * x_stride + k;
            __m256 w = _mm256_broadcast_ss(c + i);
            for (size_t v = 0; v < kWidth / 8; ++v)
                acc[v] = _mm256_fmadd_ps(w, _mm256_loadu_ps(x + 8 * v), acc[v]);
        }
        for (size_t v = 0; v < kWidth / 8; ++v) _mm256_storeu_ps(y + k + 8 * v, acc[v]);
    }
    for (size_t k = vec_end; k < length; ++k) {
        float v = 0;
        for (int i = 0; i < n; ++i) v += c[i] * X[size_t(i) * x_stride + k];
        y[k] = v;
    }
}

__attribute__((target("avx2,fma"))) double sum_squares_avx2(const float* x, size_t n) {
    constexpr size_t kFlush = 1 << 12;  // float lanes flushed to double every 4096 values
    double total = 0;
    for (size_t b = 0; b < n; b += kFlush) {
        const size_t e = std::min(n, b + kFlush);
        __m256 a0 = _mm256_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
        size_t k = b;
        for (; k + 32 <= e; k += 32) {
            __m256 v0 = _mm256_loadu_ps(x + k), v1 = _mm256_loadu_ps(x + k + 8);
            __m256 v2 = _mm256_loadu_ps(x + k + 16), v3 = _mm256_loadu_ps(x + k + 24);
            a0 = _mm256_fmadd_ps(v0, v0, a0);
            a1 = _mm256_fmadd_ps(v1, v1, a1);
            a2 = _mm256_fmadd_ps(v2, v2, a2);
            a3 = _mm256_fmadd_ps(v3, v3, a3);
        }
        total += hsum(_mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
        for (; k < e; ++k) total += double(x[k]) * double(x[k]);
    }
    return total;
}

}  // namespace

bool block_kernels_use_avx2() { return cpu_has_avx2(); }

void add_gram(const float* rows, int n, size_t row_stride, size_t length, double* G,
              GramScratch& scratch) {
    if (n <= 0 || length == 0) return;
    if (!cpu_has_avx2()) return gram_generic(rows, n, row_stride, length, G);
    const int row_tiles = (n + kGramMR - 1) / kGramMR;
    const int col_tiles = (n + kGramNR - 1) / kGramNR;
    const int padded = std::max(row_tiles * kGramMR, col_tiles * kGramNR);
    scratch.zeros.resize(kGramSegment, 0.0f);
    std::vector<const float*>& row = scratch.rows;
    row.assign(size_t(padded), scratch.zeros.data());
    for (size_t s0 = 0; s0 < length; s0 += kGramSegment) {
        const size_t len = std::min(kGramSegment, length - s0);
        for (int i = 0; i < n; ++i) row[size_t(i)] = rows + size_t(i) * row_stride + s0;
        gram_segment_avx2(row.data(), n, row_tiles, col_tiles, len, G);
    }
}

void symmetrize_upper(double* G, int n) {
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < i; ++j)
            G[size_t(i) * size_t(n) + size_t(j)] = G[size_t(j) * size_t(n) + size_t(i)];
}

void project_rows(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                  size_t y_stride, size_t length) {
    if (m <= 0 || length == 0) return;
    if (!cpu_has_avx2()) return project_generic(M, m, n, X, x_stride, Y, y_stride, length);
    const int padded = (m + kProjMR - 1) / kProjMR * kProjMR;
    std::vector<float> Mpad(size_t(padded) * size_t(n), 0.0f);
    std::copy(M, M + size_t(m) * size_t(n), Mpad.begin());
    project_avx2(Mpad.data(), m, n, X, x_stride, Y, y_stride, length);
}

void combine_rows(const float* c, int n, const float* X, size_t x_stride, float* y,
                  size_t length) {
    if (cpu_has_avx2()) return combine_avx2(c, n, X, x_stride, y, length);
    std::fill(y, y + length, 0.0f);
    for (int i = 0; i < n; ++i)
        for (size_t k = 0; k < length; ++k) y[k] += c[i] * X[size_t(i) * x_stride + k];
}

double sum_squares(const float* x, size_t n) {
    if (cpu_has_avx2()) return sum_squares_avx2(x, n);
    double total = 0;
    for (size_t k = 0; k < n; ++k) total += double(x[k]) * double(x[k]);
    return total;
}

}  // namespace btf
