#include "fitting/block_kernels.h"

#include <immintrin.h>

#include <algorithm>

// GCC 12 reports false "maybe uninitialized" inside its own AVX-512 headers, and ABI notes
// for the __m512 helpers, which are internal to this file.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wpsabi"

namespace btf {

namespace {

// Gram segments: every tile pair runs over a segment while its rows sit in L2.
constexpr size_t kSegment = 1024;
constexpr size_t kPackStride = kSegment + 16;  // packed rows one cache line off 4 KiB
// Rows farther apart than this (floats) are packed: the hardware prefetchers and the TLB
// lose track of dozens of such streams, and power-of-two strides share one cache set.
constexpr size_t kFarApart = size_t(1) << 15;
constexpr size_t kProjChunk = 256;
constexpr size_t kProjStride = kProjChunk + 16;

// ---- AVX2 / FMA -------------------------------------------------------------------------
// Gram tile 3 × 4 rows: 12 accumulators + 3 row registers fit the 16 ymm registers.
constexpr int kAvx2GramMR = 3, kAvx2GramNR = 4;
// Projection tile 6 rows × 16 columns: 12 accumulators.
constexpr int kAvx2ProjMR = 6;

__attribute__((target("avx2,fma"))) inline double hsum256(__m256 v) {
    __m128 lo = _mm256_castps256_ps128(v), hi = _mm256_extractf128_ps(v, 1);
    __m256d d = _mm256_add_pd(_mm256_cvtps_pd(lo), _mm256_cvtps_pd(hi));
    __m128d s = _mm_add_pd(_mm256_castpd256_pd128(d), _mm256_extractf128_pd(d, 1));
    return _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
}

__attribute__((target("avx2,fma"))) void gram_segment_avx2(const float* const* row, int n,
                                                           int row_tiles, int col_tiles,
                                                           size_t length, double* G) {
    const size_t vec_end = length & ~size_t(7);
    for (int I = 0; I < row_tiles; ++I) {
        const int i0 = I * kAvx2GramMR;
        const float *a0 = row[i0], *a1 = row[i0 + 1], *a2 = row[i0 + 2];
        for (int J = 0; J < col_tiles; ++J) {
            const int j0 = J * kAvx2GramNR;
            if (j0 + kAvx2GramNR - 1 < i0) continue;  // tile entirely below the diagonal
            __m256 c[kAvx2GramMR][kAvx2GramNR];
#pragma GCC unroll 4
            for (int r = 0; r < kAvx2GramMR; ++r)
#pragma GCC unroll 4
                for (int q = 0; q < kAvx2GramNR; ++q) c[r][q] = _mm256_setzero_ps();
            for (size_t k = 0; k < vec_end; k += 8) {
                const __m256 x0 = _mm256_loadu_ps(a0 + k), x1 = _mm256_loadu_ps(a1 + k),
                             x2 = _mm256_loadu_ps(a2 + k);
#pragma GCC unroll 4
                for (int q = 0; q < kAvx2GramNR; ++q) {
                    const __m256 y = _mm256_loadu_ps(row[j0 + q] + k);
                    c[0][q] = _mm256_fmadd_ps(x0, y, c[0][q]);
                    c[1][q] = _mm256_fmadd_ps(x1, y, c[1][q]);
                    c[2][q] = _mm256_fmadd_ps(x2, y, c[2][q]);
                }
            }
            // Sums leave the registers through a copy, so that `c` is only ever indexed by
            // constants and stays in registers inside the loop.
            double sums[kAvx2GramMR][kAvx2GramNR];
#pragma GCC unroll 4
            for (int r = 0; r < kAvx2GramMR; ++r)
#pragma GCC unroll 4
                for (int q = 0; q < kAvx2GramNR; ++q) sums[r][q] = hsum256(c[r][q]);
            for (int r = 0; r < kAvx2GramMR && i0 + r < n; ++r) {
                const int i = i0 + r;
                for (int q = 0; q < kAvx2GramNR; ++q) {
                    const int j = j0 + q;
                    if (j < i || j >= n) continue;
                    double s = sums[r][q];
                    for (size_t k = vec_end; k < length; ++k)
                        s += double(row[i][k]) * double(row[j][k]);
                    G[size_t(i) * size_t(n) + size_t(j)] += s;
                }
            }
        }
    }
}

__attribute__((target("avx2,fma"))) void project_chunk_avx2(const float* Mpad, int m, int n,
                                                            const float* X, size_t xs,
                                                            float* Y, size_t ys,
                                                            size_t length) {
    const int m_blocks = (m + kAvx2ProjMR - 1) / kAvx2ProjMR;
    const size_t vec_end = length & ~size_t(15);
    for (int sb = 0; sb < m_blocks; ++sb) {
        const float* Mb = Mpad + size_t(sb) * kAvx2ProjMR * size_t(n);
        const int rows = std::min(kAvx2ProjMR, m - sb * kAvx2ProjMR);
        float* Yb = Y + size_t(sb) * kAvx2ProjMR * ys;
        for (size_t k = 0; k < vec_end; k += 16) {
            __m256 acc[kAvx2ProjMR][2];
#pragma GCC unroll 6
            for (int s = 0; s < kAvx2ProjMR; ++s) acc[s][0] = acc[s][1] = _mm256_setzero_ps();
            for (int i = 0; i < n; ++i) {
                const float* x = X + size_t(i) * xs + k;
                const __m256 x0 = _mm256_loadu_ps(x), x1 = _mm256_loadu_ps(x + 8);
#pragma GCC unroll 6
                for (int s = 0; s < kAvx2ProjMR; ++s) {
                    const __m256 w = _mm256_broadcast_ss(Mb + size_t(s) * size_t(n) + size_t(i));
                    acc[s][0] = _mm256_fmadd_ps(w, x0, acc[s][0]);
                    acc[s][1] = _mm256_fmadd_ps(w, x1, acc[s][1]);
                }
            }
#pragma GCC unroll 6
            for (int s = 0; s < kAvx2ProjMR; ++s) {
                if (s >= rows) break;
                _mm256_storeu_ps(Yb + size_t(s) * ys + k, acc[s][0]);
                _mm256_storeu_ps(Yb + size_t(s) * ys + k + 8, acc[s][1]);
            }
        }
        for (int s = 0; s < rows; ++s)
            for (size_t k = vec_end; k < length; ++k) {
                float v = 0;
                for (int i = 0; i < n; ++i) v += Mb[size_t(s) * n + i] * X[size_t(i) * xs + k];
                Yb[size_t(s) * ys + k] = v;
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
            const __m256 w = _mm256_broadcast_ss(c + i);
#pragma GCC unroll 8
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
            const __m256 v0 = _mm256_loadu_ps(x + k), v1 = _mm256_loadu_ps(x + k + 8);
            const __m256 v2 = _mm256_loadu_ps(x + k + 16), v3 = _mm256_loadu_ps(x + k + 24);
            a0 = _mm256_fmadd_ps(v0, v0, a0);
            a1 = _mm256_fmadd_ps(v1, v1, a1);
            a2 = _mm256_fmadd_ps(v2, v2, a2);
            a3 = _mm256_fmadd_ps(v3, v3, a3);
        }
        total += hsum256(_mm256_add_ps(_mm256_add_ps(a0, a1), _mm256_add_ps(a2, a3)));
        for (; k < e; ++k) total += double(x[k]) * double(x[k]);
    }
    return total;
}

// ---- AVX-512 ----------------------------------------------------------------------------
// Gram tile 4 × 6 rows: 24 accumulators + 4 row registers of the 32 zmm registers.
constexpr int kAvx512GramMR = 4, kAvx512GramNR = 6;
// Projection tile 4 rows × 64 columns: 16 accumulators.
constexpr int kAvx512ProjMR = 4;

#define BTF_AVX512 __attribute__((target("avx512f,avx512dq,avx2,fma")))

BTF_AVX512 inline double hsum512(__m512 v) {
    const __m512d lo = _mm512_cvtps_pd(_mm512_castps512_ps256(v));
    const __m512d hi = _mm512_cvtps_pd(_mm512_extractf32x8_ps(v, 1));
    return _mm512_reduce_add_pd(_mm512_add_pd(lo, hi));
}

BTF_AVX512 inline __mmask16 tail_mask(size_t remaining) {
    return remaining >= 16 ? __mmask16(0xffff) : __mmask16((1u << remaining) - 1u);
}

BTF_AVX512 void gram_segment_avx512(const float* const* row, int n, int row_tiles,
                                    int col_tiles, size_t length, double* G) {
    const size_t full = length & ~size_t(15);
    const __mmask16 tail = tail_mask(length - full);
    for (int I = 0; I < row_tiles; ++I) {
        const int i0 = I * kAvx512GramMR;
        const float *a0 = row[i0], *a1 = row[i0 + 1], *a2 = row[i0 + 2], *a3 = row[i0 + 3];
        for (int J = 0; J < col_tiles; ++J) {
            const int j0 = J * kAvx512GramNR;
            if (j0 + kAvx512GramNR - 1 < i0) continue;
            const float* b[kAvx512GramNR];
#pragma GCC unroll 6
            for (int q = 0; q < kAvx512GramNR; ++q) b[q] = row[j0 + q];
            __m512 c[kAvx512GramMR][kAvx512GramNR];
#pragma GCC unroll 4
            for (int r = 0; r < kAvx512GramMR; ++r)
#pragma GCC unroll 6
                for (int q = 0; q < kAvx512GramNR; ++q) c[r][q] = _mm512_setzero_ps();
            for (size_t k = 0; k < length; k += 16) {
                const __mmask16 mask = k < full ? __mmask16(0xffff) : tail;
                const __m512 x0 = _mm512_maskz_loadu_ps(mask, a0 + k);
                const __m512 x1 = _mm512_maskz_loadu_ps(mask, a1 + k);
                const __m512 x2 = _mm512_maskz_loadu_ps(mask, a2 + k);
                const __m512 x3 = _mm512_maskz_loadu_ps(mask, a3 + k);
#pragma GCC unroll 6
                for (int q = 0; q < kAvx512GramNR; ++q) {
                    const __m512 y = _mm512_maskz_loadu_ps(mask, b[q] + k);
                    c[0][q] = _mm512_fmadd_ps(x0, y, c[0][q]);
                    c[1][q] = _mm512_fmadd_ps(x1, y, c[1][q]);
                    c[2][q] = _mm512_fmadd_ps(x2, y, c[2][q]);
                    c[3][q] = _mm512_fmadd_ps(x3, y, c[3][q]);
                }
            }
            double sums[kAvx512GramMR][kAvx512GramNR];
#pragma GCC unroll 4
            for (int r = 0; r < kAvx512GramMR; ++r)
#pragma GCC unroll 6
                for (int q = 0; q < kAvx512GramNR; ++q) sums[r][q] = hsum512(c[r][q]);
            for (int r = 0; r < kAvx512GramMR && i0 + r < n; ++r) {
                const int i = i0 + r;
                for (int q = 0; q < kAvx512GramNR; ++q) {
                    const int j = j0 + q;
                    if (j < i || j >= n) continue;
                    G[size_t(i) * size_t(n) + size_t(j)] += sums[r][q];
                }
            }
        }
    }
}

BTF_AVX512 void project_chunk_avx512(const float* Mpad, int m, int n, const float* X,
                                     size_t xs, float* Y, size_t ys, size_t length) {
    const int m_blocks = (m + kAvx512ProjMR - 1) / kAvx512ProjMR;
    for (int sb = 0; sb < m_blocks; ++sb) {
        const float* Mb = Mpad + size_t(sb) * kAvx512ProjMR * size_t(n);
        const int rows = std::min(kAvx512ProjMR, m - sb * kAvx512ProjMR);
        float* Yb = Y + size_t(sb) * kAvx512ProjMR * ys;
        for (size_t k = 0; k < length; k += 64) {
            __mmask16 mask[4];
            for (int q = 0; q < 4; ++q)
                mask[q] = k + 16 * q < length ? tail_mask(length - k - 16 * q) : __mmask16(0);
            __m512 acc[kAvx512ProjMR][4];
#pragma GCC unroll 4
            for (int s = 0; s < kAvx512ProjMR; ++s)
#pragma GCC unroll 4
                for (int q = 0; q < 4; ++q) acc[s][q] = _mm512_setzero_ps();
            for (int i = 0; i < n; ++i) {
                const float* x = X + size_t(i) * xs + k;
                __m512 xv[4];
#pragma GCC unroll 4
                for (int q = 0; q < 4; ++q) xv[q] = _mm512_maskz_loadu_ps(mask[q], x + 16 * q);
#pragma GCC unroll 4
                for (int s = 0; s < kAvx512ProjMR; ++s) {
                    const __m512 w = _mm512_set1_ps(Mb[size_t(s) * size_t(n) + size_t(i)]);
#pragma GCC unroll 4
                    for (int q = 0; q < 4; ++q) acc[s][q] = _mm512_fmadd_ps(w, xv[q], acc[s][q]);
                }
            }
#pragma GCC unroll 4
            for (int s = 0; s < kAvx512ProjMR; ++s) {
                if (s >= rows) break;
#pragma GCC unroll 4
                for (int q = 0; q < 4; ++q)
                    _mm512_mask_storeu_ps(Yb + size_t(s) * ys + k + 16 * q, mask[q], acc[s][q]);
            }
        }
    }
}

BTF_AVX512 void combine_avx512(const float* c, int n, const float* X, size_t x_stride,
                               float* y, size_t length) {
    constexpr int kVectors = 8;
    for (size_t k = 0; k < length; k += 16 * kVectors) {
        __mmask16 mask[kVectors];
        for (int q = 0; q < kVectors; ++q)
            mask[q] = k + 16 * q < length ? tail_mask(length - k - 16 * q) : __mmask16(0);
        __m512 acc[kVectors];
        for (auto& a : acc) a = _mm512_setzero_ps();
        for (int i = 0; i < n; ++i) {
            const float* x = X + size_t(i) * x_stride + k;
            const __m512 w = _mm512_set1_ps(c[i]);
#pragma GCC unroll 8
            for (int q = 0; q < kVectors; ++q)
                acc[q] = _mm512_fmadd_ps(w, _mm512_maskz_loadu_ps(mask[q], x + 16 * q), acc[q]);
        }
#pragma GCC unroll 8
        for (int q = 0; q < kVectors; ++q) _mm512_mask_storeu_ps(y + k + 16 * q, mask[q], acc[q]);
    }
}

BTF_AVX512 double sum_squares_avx512(const float* x, size_t n) {
    constexpr size_t kFlush = 1 << 12;
    double total = 0;
    for (size_t b = 0; b < n; b += kFlush) {
        const size_t e = std::min(n, b + kFlush);
        __m512 a0 = _mm512_setzero_ps(), a1 = a0, a2 = a0, a3 = a0;
        size_t k = b;
        for (; k + 64 <= e; k += 64) {
            const __m512 v0 = _mm512_loadu_ps(x + k), v1 = _mm512_loadu_ps(x + k + 16);
            const __m512 v2 = _mm512_loadu_ps(x + k + 32), v3 = _mm512_loadu_ps(x + k + 48);
            a0 = _mm512_fmadd_ps(v0, v0, a0);
            a1 = _mm512_fmadd_ps(v1, v1, a1);
            a2 = _mm512_fmadd_ps(v2, v2, a2);
            a3 = _mm512_fmadd_ps(v3, v3, a3);
        }
        for (; k < e; k += 16) {
            const __m512 v = _mm512_maskz_loadu_ps(tail_mask(e - k), x + k);
            a0 = _mm512_fmadd_ps(v, v, a0);
        }
        total += hsum512(_mm512_add_ps(_mm512_add_ps(a0, a1), _mm512_add_ps(a2, a3)));
    }
    return total;
}

// ---- portable ---------------------------------------------------------------------------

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

void project_chunk_generic(const float* M, int m, int n, const float* X, size_t xs, float* Y,
                           size_t ys, size_t length) {
    for (int s = 0; s < m; ++s) {
        float* y = Y + size_t(s) * ys;
        std::fill(y, y + length, 0.0f);
        for (int i = 0; i < n; ++i) {
            const float w = M[size_t(s) * size_t(n) + size_t(i)];
            const float* x = X + size_t(i) * xs;
            for (size_t k = 0; k < length; ++k) y[k] += w * x[k];
        }
    }
}

}  // namespace

KernelIsa best_kernel_isa() {
    static const KernelIsa best = __builtin_cpu_supports("avx512f") &&
                                          __builtin_cpu_supports("avx512dq")
                                      ? KernelIsa::Avx512
                                  : __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")
                                      ? KernelIsa::Avx2
                                      : KernelIsa::Generic;
    return best;
}

bool kernel_isa_supported(KernelIsa isa) { return int(isa) <= int(best_kernel_isa()); }

const char* kernel_isa_name(KernelIsa isa) {
    switch (isa) {
        case KernelIsa::Avx512: return "avx512";
        case KernelIsa::Avx2: return "avx2";
        default: return "generic";
    }
}

void add_gram(const float* rows, int n, size_t row_stride, size_t length, double* G,
              KernelScratch& scratch, KernelIsa isa) {
    if (n <= 0 || length == 0) return;
    if (isa == KernelIsa::Generic) return gram_generic(rows, n, row_stride, length, G);
    const bool wide = isa == KernelIsa::Avx512;
    const int mr = wide ? kAvx512GramMR : kAvx2GramMR, nr = wide ? kAvx512GramNR : kAvx2GramNR;
    const int row_tiles = (n + mr - 1) / mr, col_tiles = (n + nr - 1) / nr;
    const int padded = std::max(row_tiles * mr, col_tiles * nr);
    const bool pack = row_stride > kFarApart;
    // Packed rows (when packing), then one zero row that pads the last tiles.
    const size_t zero_at = pack ? size_t(n) * kPackStride : 0;
    scratch.packed.resize(zero_at + kSegment);
    std::fill(scratch.packed.begin() + ptrdiff_t(zero_at), scratch.packed.end(), 0.0f);
    scratch.rows.assign(size_t(padded), scratch.packed.data() + zero_at);
    for (size_t s0 = 0; s0 < length; s0 += kSegment) {
        const size_t len = std::min(kSegment, length - s0);
        for (int i = 0; i < n; ++i) {
            const float* src = rows + size_t(i) * row_stride + s0;
            if (pack) {
                float* dst = scratch.packed.data() + size_t(i) * kPackStride;
                std::copy(src, src + len, dst);
                src = dst;
            }
            scratch.rows[size_t(i)] = src;
        }
        if (wide)
            gram_segment_avx512(scratch.rows.data(), n, row_tiles, col_tiles, len, G);
        else
            gram_segment_avx2(scratch.rows.data(), n, row_tiles, col_tiles, len, G);
    }
}

void symmetrize_upper(double* G, int n) {
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < i; ++j)
            G[size_t(i) * size_t(n) + size_t(j)] = G[size_t(j) * size_t(n) + size_t(i)];
}

void project_rows(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                  size_t y_stride, size_t length, KernelScratch& scratch, KernelIsa isa) {
    if (m <= 0 || length == 0) return;
    const int mr = isa == KernelIsa::Avx512 ? kAvx512ProjMR : kAvx2ProjMR;
    const int padded = (m + mr - 1) / mr * mr;
    scratch.weights.assign(size_t(padded) * size_t(n), 0.0f);
    std::copy(M, M + size_t(m) * size_t(n), scratch.weights.begin());
    const bool pack = x_stride > kFarApart, stage = y_stride > kFarApart;
    if (pack) scratch.packed.resize(size_t(n) * kProjStride);
    if (stage) scratch.staged.resize(size_t(m) * kProjStride);
    for (size_t k0 = 0; k0 < length; k0 += kProjChunk) {
        const size_t kc = std::min(kProjChunk, length - k0);
        const float* xb = X + k0;
        size_t xs = x_stride;
        if (pack) {
            for (int i = 0; i < n; ++i)
                std::copy(xb + size_t(i) * x_stride, xb + size_t(i) * x_stride + kc,
                          scratch.packed.data() + size_t(i) * kProjStride);
            xb = scratch.packed.data();
            xs = kProjStride;
        }
        float* yb = stage ? scratch.staged.data() : Y + k0;
        const size_t ys = stage ? kProjStride : y_stride;
        switch (isa) {
            case KernelIsa::Avx512:
                project_chunk_avx512(scratch.weights.data(), m, n, xb, xs, yb, ys, kc);
                break;
            case KernelIsa::Avx2:
                project_chunk_avx2(scratch.weights.data(), m, n, xb, xs, yb, ys, kc);
                break;
            default: project_chunk_generic(M, m, n, xb, xs, yb, ys, kc);
        }
        if (stage)
            for (int s = 0; s < m; ++s)
                std::copy(yb + size_t(s) * kProjStride, yb + size_t(s) * kProjStride + kc,
                          Y + size_t(s) * y_stride + k0);
    }
}

void combine_rows(const float* c, int n, const float* X, size_t x_stride, float* y,
                  size_t length, KernelIsa isa) {
    if (isa == KernelIsa::Avx512) return combine_avx512(c, n, X, x_stride, y, length);
    if (isa == KernelIsa::Avx2) return combine_avx2(c, n, X, x_stride, y, length);
    std::fill(y, y + length, 0.0f);
    for (int i = 0; i < n; ++i)
        for (size_t k = 0; k < length; ++k) y[k] += c[i] * X[size_t(i) * x_stride + k];
}

double sum_squares(const float* x, size_t n, KernelIsa isa) {
    if (isa == KernelIsa::Avx512) return sum_squares_avx512(x, n);
    if (isa == KernelIsa::Avx2) return sum_squares_avx2(x, n);
    double total = 0;
    for (size_t k = 0; k < n; ++k) total += double(x[k]) * double(x[k]);
    return total;
}

}  // namespace btf
