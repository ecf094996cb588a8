// The kernels of raw_tau_row, bilerp_row and nearest_row (time_surface.hpp): each must equal its
// plain C++ twin (raw_tau_row_scalar, bilerp_row_scalar, nearest_row_scalar in time_surface.cpp) bit for
// bit (tests/unit/frontend_time_surface_kernels_test.cpp). A kernel does the leading part of a row
// that fills its vectors and returns how far it got; the twin does the rest.
#include <immintrin.h>

#include <algorithm>

#include "esvo/common/isa.hpp"
#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend::detail {
namespace {

// GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_* operands of masked builtins).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// The loops of ensure_tau() in vector lanes. Every lane does exactly the IEEE operations of the twin
// (tau_of_age(), bilerp(); no FMA: -ffp-contract=off) on the same values: the same bits.

// The constants of tau_of_age() in vector registers.
struct TauConsts {
  __m512d inv_decay, steps, limit;
  __m256 one;
};
[[ESVO_TARGET_AVX512]] inline TauConsts tau_consts(double inv_decay) noexcept {
  return {_mm512_set1_pd(inv_decay), _mm512_set1_pd(kExpSteps),
          _mm512_set1_pd(static_cast<double>(kExpRange) * kExpSteps), _mm256_set1_ps(1.0F)};
}

// detail::tau_of_age(dt[k], true) of 8 ages dt >= 0.
[[ESVO_TARGET_AVX512]] inline __m256 tau_of_age8(__m512i dt, const TauConsts& c, const float* table) noexcept {
  const __m512d x = _mm512_mul_pd(_mm512_mul_pd(_mm512_cvtepi64_pd(dt), c.inv_decay), c.steps);
  // std::min(x, limit) = limit < x ? limit : x
  const __m512d xc = _mm512_mask_blend_pd(_mm512_cmp_pd_mask(c.limit, x, _CMP_LT_OQ), x, c.limit);
  const __m256i ki = _mm512_cvttpd_epi32(xc);
  const __m256 frac = _mm512_cvtpd_ps(_mm512_sub_pd(xc, _mm512_cvtepi32_pd(ki)));
  // table[k] and table[k + 1] by one 64-bit gather (the low and high half of each lane)
  const __m512i pair = _mm512_i32gather_epi64(ki, table, 4);
  const __m256 t0 = _mm256_castsi256_ps(_mm512_cvtepi64_epi32(pair));
  const __m256 t1 = _mm256_castsi256_ps(_mm512_cvtepi64_epi32(_mm512_srli_epi64(pair, 32)));
  const __m256 value = _mm256_add_ps(t0, _mm256_mul_ps(frac, _mm256_sub_ps(t1, t0)));
  const __m256 scale = _mm256_maskz_mov_ps(_mm512_cmp_pd_mask(x, c.limit, _CMP_LT_OQ), c.one);
  return _mm256_mul_ps(value, scale);
}

// out[k] = tau_of_age(max(t_us - max(t_last[2k], t_last[2k + 1]), 0), true) for k in [0, n); returns
// how many it did (a multiple of 8).
[[ESVO_TARGET_AVX512]] std::size_t raw_tau_avx512(const std::int64_t* t_last, std::size_t n, std::int64_t t_us,
                                                  double inv_decay, const float* table, float* out) noexcept {
  const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
  const __m512i odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
  const __m512i vt = _mm512_set1_epi64(t_us), zero = _mm512_setzero_si512();
  const TauConsts c = tau_consts(inv_decay);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const std::int64_t* p = t_last + 2 * k;
    const __m512i a = _mm512_loadu_si512(p), b = _mm512_loadu_si512(p + 8);
    const __m512i latest =
        _mm512_max_epi64(_mm512_permutex2var_epi64(a, even, b), _mm512_permutex2var_epi64(a, odd, b));
    const __m512i dt = _mm512_max_epi64(_mm512_sub_epi64(vt, latest), zero);
    _mm256_storeu_ps(out + k, tau_of_age8(dt, c, table));
  }
  return k;
}

// dst[q] = bilerp of the cell of rect pixel q (cell[q] < 0: 0) for q in [0, n); `tau` is the raw tau
// of the raw image (row stride rw). Returns how many pixels it did (a multiple of 8).
[[ESVO_TARGET_AVX2]] int bilerp_avx2(const std::int32_t* cell, const float* fx, const float* fy, int n,
                                     const float* tau, std::int32_t rw, float* dst) noexcept {
  const __m256i minus_one = _mm256_set1_epi32(-1);
  const __m256 zero = _mm256_setzero_ps();
  int q = 0;
  for (; q + 8 <= n; q += 8) {
    const __m256i c = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(cell + q));
    const __m256i valid = _mm256_cmpgt_epi32(c, minus_one);
    const __m256 mask = _mm256_castsi256_ps(valid);
    const __m256i off = _mm256_and_si256(c, valid);  // 0 where invalid
    const __m256 t00 = _mm256_mask_i32gather_ps(zero, tau, off, mask, 4);
    const __m256 t10 = _mm256_mask_i32gather_ps(zero, tau + 1, off, mask, 4);
    const __m256 t01 = _mm256_mask_i32gather_ps(zero, tau + rw, off, mask, 4);
    const __m256 t11 = _mm256_mask_i32gather_ps(zero, tau + rw + 1, off, mask, 4);
    const __m256 vfx = _mm256_loadu_ps(fx + q), vfy = _mm256_loadu_ps(fy + q);
    const __m256 top = _mm256_add_ps(t00, _mm256_mul_ps(vfx, _mm256_sub_ps(t10, t00)));
    const __m256 bottom = _mm256_add_ps(t01, _mm256_mul_ps(vfx, _mm256_sub_ps(t11, t01)));
    const __m256 value = _mm256_add_ps(top, _mm256_mul_ps(vfy, _mm256_sub_ps(bottom, top)));
    _mm256_storeu_ps(dst + q, _mm256_blendv_ps(zero, value, mask));
  }
  return q;
}

// bilerp_avx2() in blocks of 16 pixels: a planned block (BilerpBlock, rows > 0) takes its
// four corner values from runs of 32 raw values of its rows by permutation; the others gather. Same
// values, same arithmetic: same bits. Returns how many pixels it did.
[[ESVO_TARGET_AVX512]] int bilerp_avx512(const std::int32_t* cell, const BilerpBlock* blocks, const float* fx,
                                         const float* fy, int n, const float* tau, std::int32_t rw,
                                         float* dst) noexcept {
  const __m512i one = _mm512_set1_epi32(1), minus_one = _mm512_set1_epi32(-1), vrw = _mm512_set1_epi32(rw);
  const __m512 zero = _mm512_setzero_ps();
  int q = 0;
  for (int i = 0; q + kBilerpBlock <= n; ++i, q += kBilerpBlock) {
    const __m512i c = _mm512_loadu_si512(cell + q);
    const BilerpBlock& blk = blocks[i];
    __m512 t00, t10, t01, t11;
    __mmask16 valid = 0xFFFF;
    if (blk.rows > 0) {
      // Column of each cell within the runs: c - base - d * rw for a cell d rows below the first.
      __m512i o = _mm512_sub_epi32(c, _mm512_set1_epi32(blk.base));
      for (int r = 1; r < blk.rows; ++r) o = _mm512_mask_sub_epi32(o, blk.below[r - 1], o, vrw);
      const __m512i o1 = _mm512_add_epi32(o, one);
      const float* run = tau + blk.base;
      __m512 lo = _mm512_loadu_ps(run), hi = _mm512_loadu_ps(run + 16);
      t00 = _mm512_permutex2var_ps(lo, o, hi);
      t10 = _mm512_permutex2var_ps(lo, o1, hi);
      run += rw;
      lo = _mm512_loadu_ps(run);
      hi = _mm512_loadu_ps(run + 16);
      t01 = _mm512_permutex2var_ps(lo, o, hi);
      t11 = _mm512_permutex2var_ps(lo, o1, hi);
      for (int r = 1; r < blk.rows; ++r) {
        // Cells in rows >= r below the first: their top corners are in this run, their bottom ones next.
        const __mmask16 k = blk.below[r - 1];
        t00 = _mm512_mask_mov_ps(t00, k, t01);
        t10 = _mm512_mask_mov_ps(t10, k, t11);
        run += rw;
        lo = _mm512_loadu_ps(run);
        hi = _mm512_loadu_ps(run + 16);
        t01 = _mm512_mask_mov_ps(t01, k, _mm512_permutex2var_ps(lo, o, hi));
        t11 = _mm512_mask_mov_ps(t11, k, _mm512_permutex2var_ps(lo, o1, hi));
      }
    } else {
      valid = _mm512_cmpgt_epi32_mask(c, minus_one);
      t00 = _mm512_mask_i32gather_ps(zero, valid, c, tau, 4);
      t10 = _mm512_mask_i32gather_ps(zero, valid, c, tau + 1, 4);
      t01 = _mm512_mask_i32gather_ps(zero, valid, c, tau + rw, 4);
      t11 = _mm512_mask_i32gather_ps(zero, valid, c, tau + rw + 1, 4);
    }
    const __m512 vfx = _mm512_loadu_ps(fx + q), vfy = _mm512_loadu_ps(fy + q);
    const __m512 top = _mm512_add_ps(t00, _mm512_mul_ps(vfx, _mm512_sub_ps(t10, t00)));
    const __m512 bottom = _mm512_add_ps(t01, _mm512_mul_ps(vfx, _mm512_sub_ps(t11, t01)));
    const __m512 value = _mm512_add_ps(top, _mm512_mul_ps(vfy, _mm512_sub_ps(bottom, top)));
    _mm512_storeu_ps(dst + q, _mm512_maskz_mov_ps(valid, value));
  }
  return q;
}

// dst[q] = tau[index[q]] (0 where index[q] < 0) in blocks of 16 pixels, planned blocks by permutations
// of runs of tau as in bilerp_avx512(). Returns how many pixels it did.
[[ESVO_TARGET_AVX512]] int nearest_avx512(const std::int32_t* index, const BilerpBlock* blocks, int n, const float* tau,
                                          std::int32_t rw, float* dst) noexcept {
  const __m512i minus_one = _mm512_set1_epi32(-1), vrw = _mm512_set1_epi32(rw);
  const __m512 zero = _mm512_setzero_ps();
  int q = 0;
  for (int i = 0; q + kBilerpBlock <= n; ++i, q += kBilerpBlock) {
    const __m512i c = _mm512_loadu_si512(index + q);
    const BilerpBlock& blk = blocks[i];
    __m512 t;
    if (blk.rows > 0) {
      __m512i o = _mm512_sub_epi32(c, _mm512_set1_epi32(blk.base));
      for (int r = 1; r < blk.rows; ++r) o = _mm512_mask_sub_epi32(o, blk.below[r - 1], o, vrw);
      const float* run = tau + blk.base;
      t = _mm512_permutex2var_ps(_mm512_loadu_ps(run), o, _mm512_loadu_ps(run + 16));
      for (int r = 1; r < blk.rows; ++r) {
        run += rw;
        t = _mm512_mask_mov_ps(t, blk.below[r - 1],
                               _mm512_permutex2var_ps(_mm512_loadu_ps(run), o, _mm512_loadu_ps(run + 16)));
      }
    } else {
      t = _mm512_mask_i32gather_ps(zero, _mm512_cmpgt_epi32_mask(c, minus_one), c, tau, 4);
    }
    _mm512_storeu_ps(dst + q, t);
  }
  return q;
}

#pragma GCC diagnostic pop

}  // namespace

void raw_tau_row(const std::int64_t* t_last, std::size_t n, std::int64_t t_us, double inv_decay, const float* table,
                 float* out) noexcept {
  const std::size_t k = active_isa() == Isa::Avx512 ? raw_tau_avx512(t_last, n, t_us, inv_decay, table, out) : 0;
  raw_tau_row_scalar(t_last + 2 * k, n - k, t_us, inv_decay, table, out + k);
}

void nearest_row(const std::int32_t* index, const BilerpBlock* blocks, int n, const float* tau, std::int32_t rw,
                 float* dst) noexcept {
  const int q = active_isa() == Isa::Avx512 ? nearest_avx512(index, blocks, n, tau, rw, dst) : 0;
  nearest_row_scalar(index + q, n - q, tau, dst + q);
}

void bilerp_row(const std::int32_t* cell, const BilerpBlock* blocks, const float* fx, const float* fy, int n,
                const float* tau, std::int32_t rw, float* dst) noexcept {
  const Isa isa = active_isa();
  int q = isa == Isa::Avx512 ? bilerp_avx512(cell, blocks, fx, fy, n, tau, rw, dst) : 0;
  if (isa != Isa::Scalar) q += bilerp_avx2(cell + q, fx + q, fy + q, n - q, tau, rw, dst + q);
  bilerp_row_scalar(cell + q, fx + q, fy + q, n - q, tau, rw, dst + q);
}

}  // namespace esvo::frontend::detail
