#include "fitting/half_float.h"

#include <Eigen/Core>

#if defined(__x86_64__) || defined(__i386__)
#include <cpuid.h>
#include <immintrin.h>
#define BTF_X86 1
#endif

namespace btf {

namespace {

bool portable_to_halves(const float* in, uint16_t* out, size_t n) {
    bool exact = true;
    for (size_t i = 0; i < n; ++i) {
        const Eigen::half h(in[i]);
        exact &= float(h) == in[i];
        out[i] = Eigen::numext::bit_cast<uint16_t>(h);
    }
    return exact;
}

void portable_to_floats(const uint16_t* in, float* out, size_t n) {
    for (size_t i = 0; i < n; ++i) out[i] = float(Eigen::numext::bit_cast<Eigen::half>(in[i]));
}

#ifdef BTF_X86
__attribute__((target("avx,f16c"))) bool f16c_to_halves(const float* in, uint16_t* out, size_t n) {
    size_t i = 0;
    __m256 differ = _mm256_setzero_ps();
    for (; i + 8 <= n; i += 8) {
        const __m256 x = _mm256_loadu_ps(in + i);
        const __m128i h = _mm256_cvtps_ph(x, _MM_FROUND_TO_NEAREST_INT);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(out + i), h);
        // NaN != NaN counts as inexact, as in the portable path.
        differ = _mm256_or_ps(differ, _mm256_cmp_ps(_mm256_cvtph_ps(h), x, _CMP_NEQ_UQ));
    }
    bool exact = _mm256_movemask_ps(differ) == 0;
    return portable_to_halves(in + i, out + i, n - i) && exact;
}

__attribute__((target("avx,f16c"))) void f16c_to_floats(const uint16_t* in, float* out, size_t n) {
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        _mm256_storeu_ps(
            out + i, _mm256_cvtph_ps(_mm_loadu_si128(reinterpret_cast<const __m128i*>(in + i))));
    portable_to_floats(in + i, out + i, n - i);
}

/// F16C and AVX in the processor (CPUID leaf 1), and the YMM state enabled by the operating
/// system (OSXSAVE, then XCR0's SSE and AVX bits). By hand: Clang's __builtin_cpu_supports
/// does not know "f16c".
bool detect_f16c() {
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (!__get_cpuid(1, &a, &b, &c, &d)) return false;
    if (!(c & bit_F16C) || !(c & bit_AVX) || !(c & bit_OSXSAVE)) return false;
    unsigned lo = 0, hi = 0;
    __asm__("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    return (lo & 0x6) == 0x6;
}

bool has_f16c() {
    static const bool yes = detect_f16c();
    return yes;
}
#else
bool f16c_to_halves(const float*, uint16_t*, size_t) {
    return false;
}
void f16c_to_floats(const uint16_t*, float*, size_t) {}
bool has_f16c() {
    return false;
}
#endif

}  // namespace

bool floats_to_halves(const float* in, uint16_t* out, size_t n) {
    return has_f16c() ? f16c_to_halves(in, out, n) : portable_to_halves(in, out, n);
}

void halves_to_floats(const uint16_t* in, float* out, size_t n) {
    if (has_f16c()) return f16c_to_floats(in, out, n);
    portable_to_floats(in, out, n);
}

}  // namespace btf
