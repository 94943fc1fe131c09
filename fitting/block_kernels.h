// Block kernels for the mode computations of the data tensor: Gram accumulation
// (G += A Aᵀ) and small projections (Y = M X) over thin row blocks — a few dozen rows
// of strided pixel runs. BLAS reaches a fraction of peak on such shapes; these kernels pack
// a cache-sized chunk and run register-tiled AVX2/FMA micro-kernels (chosen at run time,
// with a portable fallback), so the mode Grams run near the FMA limit.
#pragma once

#include <cstddef>
#include <vector>

namespace btf {

/// Scratch memory for add_gram (one per thread).
struct GramScratch {
    std::vector<float> zeros;         ///< the row that pads a tile past the last row
    std::vector<const float*> rows;  ///< row pointers of the current segment
};

/// G += A Aᵀ, where row i of A is rows[i * row_stride + k] for k in [0, length).
/// G is an n × n row-major double matrix; only the upper triangle (i <= j) is updated —
/// call symmetrize_upper() once all contributions have been added.
void add_gram(const float* rows, int n, size_t row_stride, size_t length, double* G,
              GramScratch& scratch);

/// Copies the upper triangle of an n × n row-major matrix onto the lower one.
void symmetrize_upper(double* G, int n);

/// Y = M X on a block of columns: Y[s][k] = sum_i M[s * n + i] · X[i * x_stride + k] for
/// s < m, k < length. M is m × n row-major; Y rows are y_stride apart (overwritten).
void project_rows(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                  size_t y_stride, size_t length);

/// y[k] = sum_i c[i] · X[i * x_stride + k] for k < length: one image from basis images.
void combine_rows(const float* c, int n, const float* X, size_t x_stride, float* y,
                  size_t length);

/// Sum of squares of n floats (vectorised, double result): one streaming read.
double sum_squares(const float* x, size_t n);

/// True when the AVX2/FMA kernels are in use on this CPU.
bool block_kernels_use_avx2();

}  // namespace btf
