// The kernel of row_candidates (zncc.hpp): it must equal row_candidates_scalar (zncc.hpp) bit for bit
// (tests/unit/frontend_kernels_test.cpp).
#include <immintrin.h>

#include "../zncc.hpp"
#include "esvo/common/isa.hpp"

namespace esvo::frontend {
namespace {

// Windows [0, k) of a row, k the largest multiple of 8 <= n, 8 per step in double lanes (the IEEE
// operations of row_candidates_scalar): group[k / 4] assigned; *any if a bit is set. Returns k.
[[ESVO_TARGET_AVX2]] int row_candidates_avx2(const float* dots, const double* mean, const double* ss, double bb,
                                             double dsum, int n, std::uint8_t* group, bool* any) noexcept {
  const __m256d flat = _mm256_set1_pd(kFlatWindowSs), zero = _mm256_setzero_pd(), vb = _mm256_set1_pd(bb),
                vd = _mm256_set1_pd(dsum);
  int k = 0, all = 0;
  for (; k + 7 < n; k += 8) {
    const __m256d q0 = _mm256_loadu_pd(ss + k), q1 = _mm256_loadu_pd(ss + k + 4);
    const __m256d d0 = _mm256_cvtps_pd(_mm_loadu_ps(dots + k)), d1 = _mm256_cvtps_pd(_mm_loadu_ps(dots + k + 4));
    const __m256d n0 = _mm256_sub_pd(d0, _mm256_mul_pd(_mm256_loadu_pd(mean + k), vd));
    const __m256d n1 = _mm256_sub_pd(d1, _mm256_mul_pd(_mm256_loadu_pd(mean + k + 4), vd));
    const __m256d c0 =
        _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(q0, flat, _CMP_GT_OQ), _mm256_cmp_pd(n0, zero, _CMP_GT_OQ)),
                      _mm256_cmp_pd(_mm256_mul_pd(n0, n0), _mm256_mul_pd(vb, q0), _CMP_GT_OQ));
    const __m256d c1 =
        _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(q1, flat, _CMP_GT_OQ), _mm256_cmp_pd(n1, zero, _CMP_GT_OQ)),
                      _mm256_cmp_pd(_mm256_mul_pd(n1, n1), _mm256_mul_pd(vb, q1), _CMP_GT_OQ));
    const int b0 = _mm256_movemask_pd(c0), b1 = _mm256_movemask_pd(c1);
    group[k / 4] = static_cast<std::uint8_t>(b0);
    group[k / 4 + 1] = static_cast<std::uint8_t>(b1);
    all |= b0 | b1;
  }
  *any = all != 0;
  return k;
}

}  // namespace

bool row_candidates(const float* dots, const double* mean, const double* ss, double bb, double dsum, int n,
                    std::uint8_t* group) noexcept {
  int k = 0;
  bool any = false;
  switch (active_isa()) {
    case Isa::Avx512:
    case Isa::Avx2:
      k = row_candidates_avx2(dots, mean, ss, bb, dsum, n, group, &any);
      break;
    case Isa::Scalar:
      break;
  }
  const bool rest = row_candidates_scalar(dots + k, mean + k, ss + k, bb, dsum, n - k, group + k / 4);
  return any || rest;
}

}  // namespace esvo::frontend
