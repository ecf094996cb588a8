// The AVX-512 kernel of the MVSEC row conversion. It must equal its plain C++ twin,
// convert_mvsec_rows_scalar() in src/io/mvsec_convert.cpp, on the rows it converts
// (tests/unit/io_mvsec_convert_test.cpp, per ISA level).
#include "esvo/common/isa.hpp"
#include "esvo/io/mvsec_convert.hpp"

// GCC 12's unmasked AVX-512 intrinsics start from a self-initialised "undefined" vector, which
// -Wmaybe-uninitialized reports at the header line once inlined (a false positive).
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <immintrin.h>

namespace esvo::io::detail {

// 8 rows at a time: the 4 x 8 values transposed into x, y, t, p registers, the checks as masks (any
// failure: the scalar loop takes over at that group and finds the row), then the scalar operations
// lane by lane: (uint16) truncation and its exactness test, t * 1e6, truncation to int64, the
// fraction, +-1 at |frac| >= 0.5, the polarity sign.
[[ESVO_TARGET_AVX512]] std::size_t convert_mvsec_rows_avx512(const double* r, std::size_t n, double w, double h,
                                                             std::int64_t* t_out, std::uint16_t* x_out,
                                                             std::uint16_t* y_out, std::int8_t* p_out) noexcept {
  const __m512i even = _mm512_set_epi64(14, 12, 10, 8, 6, 4, 2, 0);
  const __m512i odd = _mm512_set_epi64(15, 13, 11, 9, 7, 5, 3, 1);
  const __m512d zero = _mm512_setzero_pd();
  const __m512d wv = _mm512_set1_pd(w), hv = _mm512_set1_pd(h);
  const __m512d tmax = _mm512_set1_pd(kMvsecMaxAbsSeconds);
  const __m512d mega = _mm512_set1_pd(1e6);
  const __m512d half = _mm512_set1_pd(0.5), minus_half = _mm512_set1_pd(-0.5);
  const __m512i one = _mm512_set1_epi64(1);
  const __m128i plus = _mm_set1_epi8(1), minus = _mm_set1_epi8(-1);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const double* q = r + 4 * k;
    const __m512d r0 = _mm512_loadu_pd(q), r1 = _mm512_loadu_pd(q + 8);
    const __m512d r2 = _mm512_loadu_pd(q + 16), r3 = _mm512_loadu_pd(q + 24);
    const __m512d xt01 = _mm512_permutex2var_pd(r0, even, r1), yp01 = _mm512_permutex2var_pd(r0, odd, r1);
    const __m512d xt23 = _mm512_permutex2var_pd(r2, even, r3), yp23 = _mm512_permutex2var_pd(r2, odd, r3);
    const __m512d x = _mm512_permutex2var_pd(xt01, even, xt23), t = _mm512_permutex2var_pd(xt01, odd, xt23);
    const __m512d y = _mm512_permutex2var_pd(yp01, even, yp23), p = _mm512_permutex2var_pd(yp01, odd, yp23);
    __mmask8 ok = _mm512_cmp_pd_mask(x, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(x, wv, _CMP_LT_OQ) &
                  _mm512_cmp_pd_mask(y, zero, _CMP_GE_OQ) & _mm512_cmp_pd_mask(y, hv, _CMP_LT_OQ) &
                  _mm512_cmp_pd_mask(_mm512_abs_pd(t), tmax, _CMP_LT_OQ) & _mm512_cmp_pd_mask(p, p, _CMP_ORD_Q);
    if (ok != 0xFF) [[unlikely]]
      break;
    const __m256i xi = _mm512_cvttpd_epi32(x), yi = _mm512_cvttpd_epi32(y);
    ok = _mm512_cmp_pd_mask(_mm512_cvtepi32_pd(xi), x, _CMP_EQ_OQ) &
         _mm512_cmp_pd_mask(_mm512_cvtepi32_pd(yi), y, _CMP_EQ_OQ);
    if (ok != 0xFF) [[unlikely]]
      break;
    const __m512d v = _mm512_mul_pd(t, mega);
    __m512i ti = _mm512_cvttpd_epi64(v);
    const __m512d frac = _mm512_sub_pd(v, _mm512_cvtepi64_pd(ti));
    ti = _mm512_mask_add_epi64(ti, _mm512_cmp_pd_mask(frac, half, _CMP_GE_OQ), ti, one);
    ti = _mm512_mask_sub_epi64(ti, _mm512_cmp_pd_mask(frac, minus_half, _CMP_LE_OQ), ti, one);
    _mm512_storeu_si512(t_out + k, ti);
    _mm_storeu_si128(reinterpret_cast<__m128i*>(x_out + k), _mm256_cvtepi32_epi16(xi));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(y_out + k), _mm256_cvtepi32_epi16(yi));
    const __m128i pol =
        _mm_mask_blend_epi8(static_cast<__mmask16>(_mm512_cmp_pd_mask(p, zero, _CMP_GT_OQ)), minus, plus);
    _mm_storel_epi64(reinterpret_cast<__m128i*>(p_out + k), pol);
  }
  return k;
}

}  // namespace esvo::io::detail
