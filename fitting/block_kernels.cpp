#include "fitting/block_kernels.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>

// GCC 12 reports false "(maybe) uninitialized" inside its own AVX-512 headers, and ABI notes
// for the __m512 helpers, which are internal to this file.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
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

// Walks a PrefetchRange a few cache lines per step of a kernel's inner loop.
struct PrefetchCursor {
    const char* at = nullptr;
    const char* end = nullptr;
    explicit PrefetchCursor(PrefetchRange r)
        : at(reinterpret_cast<const char*>(r.begin)),
          end(reinterpret_cast<const char*>(r.begin + r.floats)) {}
    void step() {
        if (at < end) {
            __builtin_prefetch(at, 0, 3);
            __builtin_prefetch(at + 64, 0, 3);
            at += 128;
        }
    }
    void finish() {  // what the steps did not reach
        for (; at < end; at += 64) __builtin_prefetch(at, 0, 3);
    }
};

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
                                                            const float* X, size_t xs, float* Y,
                                                            size_t ys, size_t length) {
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
                                                      size_t x_stride, float* y, size_t length) {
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
// Gram tile 4 × 4 rows: 16 accumulators. Measured on Zen 5 against 4 × 6 (24): the square
// tile wastes less on the diagonal tiles of a symmetric product (98 vs 84 GFLOP/s useful).
constexpr int kAvx512GramMR = 4, kAvx512GramNR = 4;
// Projection: weights padded to groups of 8 rows (see project_chunk_avx512).
constexpr int kAvx512ProjMR = 8;

#define BTF_AVX512 __attribute__((target("avx512f,avx512dq,avx2,fma")))

BTF_AVX512 inline double hsum512(__m512 v) {
    const __m512d lo = _mm512_cvtps_pd(_mm512_castps512_ps256(v));
    const __m512d hi = _mm512_cvtps_pd(_mm512_extractf32x8_ps(v, 1));
    return _mm512_reduce_add_pd(_mm512_add_pd(lo, hi));
}

BTF_AVX512 inline __mmask16 tail_mask(size_t remaining) {
    return remaining >= 16 ? __mmask16(0xffff) : __mmask16((1u << remaining) - 1u);
}

// Sums the lanes of 16 vectors: lane 4·(j mod 4) + j / 4 of the result is the sum of v[j]
// (so v ordered column-major, v[q·4 + r], comes out row-major, r·4 + q). Four levels of
// shuffles and adds instead of sixteen separate reductions.
BTF_AVX512 inline __m512 reduce16_avx512(const __m512* v) {
    __m512 d[8], e[4], f[2];
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i)  // 128-bit lanes 0+2 and 1+3 of each pair
        d[i] = _mm512_add_ps(_mm512_shuffle_f32x4(v[2 * i], v[2 * i + 1], 0x44),
                             _mm512_shuffle_f32x4(v[2 * i], v[2 * i + 1], 0xEE));
#pragma GCC unroll 4
    for (int i = 0; i < 4; ++i)  // then the two halves: one 128-bit lane per vector
        e[i] = _mm512_add_ps(_mm512_shuffle_f32x4(d[2 * i], d[2 * i + 1], 0x88),
                             _mm512_shuffle_f32x4(d[2 * i], d[2 * i + 1], 0xDD));
#pragma GCC unroll 2
    for (int i = 0; i < 2; ++i)  // pairs of floats inside the lanes
        f[i] = _mm512_add_ps(_mm512_unpacklo_ps(e[2 * i], e[2 * i + 1]),
                             _mm512_unpackhi_ps(e[2 * i], e[2 * i + 1]));
    return _mm512_add_ps(_mm512_shuffle_ps(f[0], f[1], 0x44), _mm512_shuffle_ps(f[0], f[1], 0xEE));
}

// One tile of G += A Aᵀ: rows i0..i0+3 against NR columns j0.. (NR = 1..4, so no work on
// columns past n). On a diagonal tile (`diag`: the column rows are the row rows) only the
// pairs q >= r are formed, from four loads. Sums leave through one transposing reduction.
template <int NR, bool diag>
BTF_AVX512 inline void gram_tile_avx512(const float* const* a, const float* const* b, size_t length,
                                        int n, int i0, int j0, double* G, PrefetchCursor& next) {
    constexpr int MR = kAvx512GramMR;
    const size_t full = length & ~size_t(15);
    const __mmask16 tail = tail_mask(length - full);
    __m512 c[MR][4];
#pragma GCC unroll 4
    for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int q = 0; q < 4; ++q) c[r][q] = _mm512_setzero_ps();
    for (size_t k = 0; k <= length; k += 16) {
        const bool last = k >= full;
        if (last && k == length) break;
        next.step();
        __m512 x[MR], y[NR];
#pragma GCC unroll 4
        for (int r = 0; r < MR; ++r)
            x[r] = last ? _mm512_maskz_loadu_ps(tail, a[r] + k) : _mm512_loadu_ps(a[r] + k);
        if (diag) {
#pragma GCC unroll 4
            for (int q = 0; q < NR; ++q) y[q] = x[q];
        } else {
#pragma GCC unroll 4
            for (int q = 0; q < NR; ++q)
                y[q] = last ? _mm512_maskz_loadu_ps(tail, b[q] + k) : _mm512_loadu_ps(b[q] + k);
        }
#pragma GCC unroll 4
        for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
            for (int q = 0; q < NR; ++q)
                if (!diag || q >= r) c[r][q] = _mm512_fmadd_ps(x[r], y[q], c[r][q]);
        if (last) break;
    }
    __m512 byq[16];
#pragma GCC unroll 4
    for (int r = 0; r < MR; ++r)
#pragma GCC unroll 4
        for (int q = 0; q < 4; ++q) byq[q * 4 + r] = c[r][q];
    alignas(64) float sums[16];  // sums[r * 4 + q]: row i0 + r, column j0 + q
    _mm512_store_ps(sums, reduce16_avx512(byq));
    for (int r = 0; r < MR && i0 + r < n; ++r)
        for (int q = diag ? r : 0; q < NR; ++q)
            G[size_t(i0 + r) * size_t(n) + size_t(j0 + q)] += double(sums[r * 4 + q]);
}

template <bool diag>
BTF_AVX512 inline void gram_tile_any_avx512(int nr, const float* const* a, const float* const* b,
                                            size_t length, int n, int i0, int j0, double* G,
                                            PrefetchCursor& next) {
    switch (nr) {
        case 1:
            return gram_tile_avx512<1, diag>(a, b, length, n, i0, j0, G, next);
        case 2:
            return gram_tile_avx512<2, diag>(a, b, length, n, i0, j0, G, next);
        case 3:
            return gram_tile_avx512<3, diag>(a, b, length, n, i0, j0, G, next);
        default:
            return gram_tile_avx512<4, diag>(a, b, length, n, i0, j0, G, next);
    }
}

// Upper triangle of G += A Aᵀ over one segment; `row` has row_tiles · 4 entries (rows past n
// point at a zero row).
BTF_AVX512 void gram_segment_avx512(const float* const* row, int n, int row_tiles, int,
                                    size_t length, double* G, PrefetchCursor& next) {
    constexpr int MR = kAvx512GramMR;
    for (int I = 0; I < row_tiles; ++I) {
        const int i0 = I * MR;
        for (int j0 = i0; j0 < n; j0 += 4) {
            const int nr = std::min(4, n - j0);
            if (j0 == i0)
                gram_tile_any_avx512<true>(nr, row + i0, row + i0, length, n, i0, j0, G, next);
            else
                gram_tile_any_avx512<false>(nr, row + i0, row + j0, length, n, i0, j0, G, next);
        }
    }
}

// Rows [0, MR) of Y = M X over columns [k, k + 16·NV): MR·NV accumulators, X loaded once
// per input row and each weight broadcast into the FMA. `masked` handles the last columns.
template <int MR, int NV, bool masked>
BTF_AVX512 inline void project_tile_avx512(const float* Mb, int n, const float* X, size_t xs,
                                           float* Y, size_t ys, int rows, size_t k,
                                           const __mmask16* mask, PrefetchCursor& next) {
    __m512 acc[MR][NV];
#pragma GCC unroll 8
    for (int s = 0; s < MR; ++s)
#pragma GCC unroll 4
        for (int q = 0; q < NV; ++q) acc[s][q] = _mm512_setzero_ps();
    for (int i = 0; i < n; ++i) {
        next.step();
        const float* x = X + size_t(i) * xs + k;
        __m512 xv[NV];
#pragma GCC unroll 4
        for (int q = 0; q < NV; ++q)
            xv[q] =
                masked ? _mm512_maskz_loadu_ps(mask[q], x + 16 * q) : _mm512_loadu_ps(x + 16 * q);
#pragma GCC unroll 8
        for (int s = 0; s < MR; ++s) {
            const __m512 w = _mm512_set1_ps(Mb[size_t(s) * size_t(n) + size_t(i)]);
#pragma GCC unroll 4
            for (int q = 0; q < NV; ++q) acc[s][q] = _mm512_fmadd_ps(w, xv[q], acc[s][q]);
        }
    }
#pragma GCC unroll 8
    for (int s = 0; s < MR; ++s) {
        if (s >= rows) break;
#pragma GCC unroll 4
        for (int q = 0; q < NV; ++q) {
            if (masked)
                _mm512_mask_storeu_ps(Y + size_t(s) * ys + k + 16 * q, mask[q], acc[s][q]);
            else
                _mm512_storeu_ps(Y + size_t(s) * ys + k + 16 * q, acc[s][q]);
        }
    }
}

// Y = M X for one chunk of columns. Mpad has its rows padded with zeros to a multiple of
// kAvx512ProjMR. Output rows go in groups of 8 (one read of X serves 8 rows, 16
// accumulators over 32 columns), a last group of up to 4 rows with 4 × 64.
BTF_AVX512 void project_chunk_avx512(const float* Mpad, int m, int n, const float* X, size_t xs,
                                     float* Y, size_t ys, size_t length, PrefetchCursor& next) {
    const size_t full32 = length & ~size_t(31), full64 = length & ~size_t(63);
    int s0 = 0;
    for (; s0 + 4 < m; s0 += 8) {  // groups of 8 (the last may be 5..8 rows)
        const float* Mb = Mpad + size_t(s0) * size_t(n);
        float* Yb = Y + size_t(s0) * ys;
        const int rows = std::min(8, m - s0);
        for (size_t k = 0; k < full32; k += 32)
            project_tile_avx512<8, 2, false>(Mb, n, X, xs, Yb, ys, rows, k, nullptr, next);
        if (full32 < length) {
            const __mmask16 mask[2] = {
                tail_mask(length - full32),
                length - full32 > 16 ? tail_mask(length - full32 - 16) : __mmask16(0)};
            project_tile_avx512<8, 2, true>(Mb, n, X, xs, Yb, ys, rows, full32, mask, next);
        }
    }
    if (s0 < m) {  // 1..4 rows left
        const float* Mb = Mpad + size_t(s0) * size_t(n);
        float* Yb = Y + size_t(s0) * ys;
        const int rows = m - s0;
        for (size_t k = 0; k < full64; k += 64)
            project_tile_avx512<4, 4, false>(Mb, n, X, xs, Yb, ys, rows, k, nullptr, next);
        if (full64 < length) {
            __mmask16 mask[4];
            for (int q = 0; q < 4; ++q)
                mask[q] =
                    full64 + 16 * q < length ? tail_mask(length - full64 - 16 * q) : __mmask16(0);
            project_tile_avx512<4, 4, true>(Mb, n, X, xs, Yb, ys, rows, full64, mask, next);
        }
    }
}

// y = cᵀ X, rows taken sixteen at a time: each group streams its rows' runs front to back
// (asking for each row's next slab while summing this one) and adds into y, which stays in
// cache. Hundreds of rows at full ranks would otherwise be hundreds of short runs per column
// slab, a pattern the hardware prefetchers do not follow (measured: 1.3–2.1 × one read of
// the basis, against 1.05–1.08 × now).
BTF_AVX512 void combine_avx512(const float* c, int n, const float* X, size_t x_stride, float* y,
                               size_t length) {
    constexpr int kVectors = 8, kGroup = 16;
    for (int g0 = 0; g0 < std::max(n, 1); g0 += kGroup) {
        const int g1 = std::min(n, g0 + kGroup);
        for (size_t k = 0; k < length; k += 16 * kVectors) {
            __mmask16 mask[kVectors];
            for (int q = 0; q < kVectors; ++q)
                mask[q] = k + 16 * q < length ? tail_mask(length - k - 16 * q) : __mmask16(0);
            __m512 acc[kVectors];
#pragma GCC unroll 8
            for (int q = 0; q < kVectors; ++q)
                acc[q] =
                    g0 == 0 ? _mm512_setzero_ps() : _mm512_maskz_loadu_ps(mask[q], y + k + 16 * q);
            for (int i = g0; i < g1; ++i) {
                const float* x = X + size_t(i) * x_stride + k;
                if (k + 16 * kVectors < length) {
#pragma GCC unroll 8
                    for (int q = 0; q < kVectors; ++q)
                        __builtin_prefetch(x + 16 * (kVectors + q), 0, 3);
                }
                const __m512 w = _mm512_set1_ps(c[i]);
#pragma GCC unroll 8
                for (int q = 0; q < kVectors; ++q)
                    acc[q] = _mm512_fmadd_ps(w, _mm512_maskz_loadu_ps(mask[q], x + 16 * q), acc[q]);
            }
#pragma GCC unroll 8
            for (int q = 0; q < kVectors; ++q)
                _mm512_mask_storeu_ps(y + k + 16 * q, mask[q], acc[q]);
        }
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
    static const KernelIsa best =
        __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") ? KernelIsa::Avx512
        : __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")       ? KernelIsa::Avx2
                                                                          : KernelIsa::Generic;
    return best;
}

bool kernel_isa_supported(KernelIsa isa) {
    return int(isa) <= int(best_kernel_isa());
}

const char* kernel_isa_name(KernelIsa isa) {
    switch (isa) {
        case KernelIsa::Avx512:
            return "avx512";
        case KernelIsa::Avx2:
            return "avx2";
        default:
            return "generic";
    }
}

void add_gram(const float* rows, int n, size_t row_stride, size_t length, double* G,
              KernelScratch& scratch, KernelIsa isa, PrefetchRange next) {
    PrefetchCursor cursor(next);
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
            gram_segment_avx512(scratch.rows.data(), n, row_tiles, col_tiles, len, G, cursor);
        else
            gram_segment_avx2(scratch.rows.data(), n, row_tiles, col_tiles, len, G);
    }
    cursor.finish();
}

void symmetrize_upper(double* G, int n) {
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < i; ++j)
            G[size_t(i) * size_t(n) + size_t(j)] = G[size_t(j) * size_t(n) + size_t(i)];
}

void project_rows(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                  size_t y_stride, size_t length, KernelScratch& scratch, KernelIsa isa,
                  PrefetchRange next) {
    PrefetchCursor cursor(next);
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
                project_chunk_avx512(scratch.weights.data(), m, n, xb, xs, yb, ys, kc, cursor);
                break;
            case KernelIsa::Avx2:
                project_chunk_avx2(scratch.weights.data(), m, n, xb, xs, yb, ys, kc);
                break;
            default:
                project_chunk_generic(M, m, n, xb, xs, yb, ys, kc);
        }
        if (stage)
            for (int s = 0; s < m; ++s)
                std::copy(yb + size_t(s) * kProjStride, yb + size_t(s) * kProjStride + kc,
                          Y + size_t(s) * y_stride + k0);
    }
    cursor.finish();
}

void combine_rows(const float* c, int n, const float* X, size_t x_stride, float* y, size_t length,
                  KernelIsa isa) {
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

float max_abs(const float* x, size_t n) {
    // SSE2 (every x86-64): maxps(v, m) keeps m where v is NaN, as std::max(m, v) does.
    const __m128 magnitude = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff));
    __m128 m0 = _mm_setzero_ps(), m1 = m0, m2 = m0, m3 = m0;
    size_t k = 0;
    for (; k + 16 <= n; k += 16) {
        m0 = _mm_max_ps(_mm_and_ps(_mm_loadu_ps(x + k), magnitude), m0);
        m1 = _mm_max_ps(_mm_and_ps(_mm_loadu_ps(x + k + 4), magnitude), m1);
        m2 = _mm_max_ps(_mm_and_ps(_mm_loadu_ps(x + k + 8), magnitude), m2);
        m3 = _mm_max_ps(_mm_and_ps(_mm_loadu_ps(x + k + 12), magnitude), m3);
    }
    alignas(16) float lanes[4];
    _mm_store_ps(lanes, _mm_max_ps(_mm_max_ps(m0, m1), _mm_max_ps(m2, m3)));
    float m = std::max(std::max(lanes[0], lanes[1]), std::max(lanes[2], lanes[3]));
    for (; k < n; ++k) m = std::max(m, std::abs(x[k]));
    return m;
}

}  // namespace btf
