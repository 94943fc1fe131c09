#include "fitting/float_buffer.h"

#include <sys/mman.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdlib>
#include <new>

namespace btf {

namespace {
constexpr size_t kHugePage = size_t(2) << 20;
constexpr size_t kTouchGrain = size_t(1) << 18;  // floats per parallel first-touch task
}  // namespace

void FloatBuffer::Free::operator()(float* p) const { std::free(p); }

FloatBuffer::FloatBuffer(size_t n) : size_(n) {
    if (n == 0) return;
    const size_t bytes = (n * sizeof(float) + kHugePage - 1) / kHugePage * kHugePage;
    const bool huge = bytes >= 4 * kHugePage;
    void* p = std::aligned_alloc(huge ? kHugePage : 64, bytes);
    if (!p) throw std::bad_alloc();
    if (huge) ::madvise(p, bytes, MADV_HUGEPAGE);  // advice only; failure is harmless
    data_.reset(static_cast<float*>(p));
    float* d = data_.get();
    tbb::parallel_for(size_t(0), (n + kTouchGrain - 1) / kTouchGrain, [&](size_t t) {
        std::fill(d + t * kTouchGrain, d + std::min(n, (t + 1) * kTouchGrain), 0.0f);
    });
}

FloatBuffer::FloatBuffer(const FloatBuffer& other) : FloatBuffer(other.size_) {
    std::copy(other.begin(), other.end(), begin());
}

FloatBuffer& FloatBuffer::operator=(const FloatBuffer& other) {
    if (this != &other) *this = FloatBuffer(other);
    return *this;
}

}  // namespace btf
