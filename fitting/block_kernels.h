// Block kernels for the mode computations of the data tensor: Gram accumulation
// (G += A Aᵀ), small projections (Y = M X) and combinations (y = cᵀ X) over thin row
// blocks — a few dozen rows of pixel runs. BLAS reaches a fraction of peak on such shapes;
// these are register-tiled AVX-512 or AVX2/FMA micro-kernels chosen at run time, with a
// portable fallback. Rows far apart in memory are packed into a cache-friendly copy first.
#pragma once

#include <cstddef>
#include <vector>

namespace btf {

/// Instruction sets the kernels are written for.
enum class KernelIsa { Generic, Avx2, Avx512 };

/// The fastest kernel set this CPU runs.
KernelIsa best_kernel_isa();
bool kernel_isa_supported(KernelIsa isa);
const char* kernel_isa_name(KernelIsa isa);

/// Memory the caller reads next (the next panel of a sweep over the tensor): a kernel asks
/// the caches for it, a line at a time spread over its own work, so the next call finds it
/// in cache. A streaming sweep reads runs of a few cache lines each, which the hardware
/// prefetchers do not follow well; this hides the memory latency behind the arithmetic.
struct PrefetchRange {
    const float* begin = nullptr;
    size_t floats = 0;
};

/// Scratch memory for the kernels (one per thread; reused between calls).
struct KernelScratch {
    std::vector<float> packed, staged, weights;
    std::vector<const float*> rows;
};

/// G += A Aᵀ, where row i of A is rows[i * row_stride + k] for k in [0, length).
/// G is an n × n row-major double matrix; only the upper triangle (i <= j) is updated —
/// call symmetrize_upper() once all contributions have been added.
void add_gram(const float* rows, int n, size_t row_stride, size_t length, double* G,
              KernelScratch& scratch, KernelIsa isa = best_kernel_isa(), PrefetchRange next = {});

/// Copies the upper triangle of an n × n row-major matrix onto the lower one.
void symmetrize_upper(double* G, int n);

/// Y = M X on a block of columns: Y[s][k] = sum_i M[s * n + i] · X[i * x_stride + k] for
/// s < m, k < length. M is m × n row-major; Y rows are y_stride apart (overwritten).
void project_rows(const float* M, int m, int n, const float* X, size_t x_stride, float* Y,
                  size_t y_stride, size_t length, KernelScratch& scratch,
                  KernelIsa isa = best_kernel_isa(), PrefetchRange next = {});

/// y[k] = sum_i c[i] · X[i * x_stride + k] for k < length: one image from basis images.
void combine_rows(const float* c, int n, const float* X, size_t x_stride, float* y, size_t length,
                  KernelIsa isa = best_kernel_isa());

/// The largest |x[k]| of n floats, NaN ignored (vectorised): one streaming read.
float max_abs(const float* x, size_t n);

/// Sum of squares of n floats (vectorised, double result): one streaming read.
double sum_squares(const float* x, size_t n, KernelIsa isa = best_kernel_isa());

}  // namespace btf
