#include "esvo/frontend/time_surface.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/check.hpp"

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#define ESVO_TAU_SIMD 1
#endif

namespace esvo::frontend {
namespace {

// Patches whose standard deviation is below this are flat: no reliable match (tau lies in [0, 1]).
constexpr double kFlatNorm = 1e-4;

// Bilinear interpolation of the four values of a cell at (fx, fy) in [0, 1)².
inline float bilerp(float t00, float t10, float t01, float t11, float fx, float fy) noexcept {
  const float top = t00 + fx * (t10 - t00);
  const float bottom = t01 + fx * (t11 - t01);
  return top + fy * (bottom - top);
}

#if defined(ESVO_TAU_SIMD)
// GCC 12 warns inside its own AVX-512 headers (_mm512_undefined_* operands of masked builtins).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// The loops of ensure_tau() in vector lanes, chosen at run time where the CPU has them. Every lane
// does exactly the IEEE operations of the scalar code (detail::tau_of_age(), bilerp(); the build has
// -ffp-contract=off and these targets no FMA) on the same values, so the results are bit-identical.

#define ESVO_AVX512_TARGET gnu::target("avx2,avx512f,avx512dq,avx512vl")

// The constants of detail::tau_of_age() in vector registers.
struct TauConsts {
  __m512d inv_decay, steps, limit;
  __m256 one;
};
[[ESVO_AVX512_TARGET]] inline TauConsts tau_consts(double inv_decay) noexcept {
  return {_mm512_set1_pd(inv_decay), _mm512_set1_pd(detail::kExpSteps),
          _mm512_set1_pd(static_cast<double>(detail::kExpRange) * detail::kExpSteps), _mm256_set1_ps(1.0F)};
}

// detail::tau_of_age(dt[k], true) of 8 ages dt >= 0.
[[ESVO_AVX512_TARGET]] inline __m256 tau_of_age8(__m512i dt, const TauConsts& c, const float* table) noexcept {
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
[[ESVO_AVX512_TARGET]] std::size_t raw_tau_avx512(const std::int64_t* t_last, std::size_t n, std::int64_t t_us,
                                                  double inv_decay, const float* table, float* out) noexcept {
  const __m512i even = _mm512_setr_epi64(0, 2, 4, 6, 8, 10, 12, 14);
  const __m512i odd = _mm512_setr_epi64(1, 3, 5, 7, 9, 11, 13, 15);
  const __m512i vt = _mm512_set1_epi64(t_us), zero = _mm512_setzero_si512();
  const TauConsts c = tau_consts(inv_decay);
  std::size_t k = 0;
  for (; k + 8 <= n; k += 8) {
    const std::int64_t* p = t_last + 2 * k;
    const __m512i a = _mm512_loadu_si512(p), b = _mm512_loadu_si512(p + 8);
    const __m512i latest = _mm512_max_epi64(_mm512_permutex2var_epi64(a, even, b), _mm512_permutex2var_epi64(a, odd, b));
    const __m512i dt = _mm512_max_epi64(_mm512_sub_epi64(vt, latest), zero);
    _mm256_storeu_ps(out + k, tau_of_age8(dt, c, table));
  }
  return k;
}

// dst[q] = bilerp of the cell of rect pixel q (cell[q] < 0: 0) for q in [0, n); `tau` is the raw tau
// of the raw image (row stride rw). Returns how many pixels it did (a multiple of 8).
[[gnu::target("avx2")]] int bilerp_avx2(const std::int32_t* cell, const float* fx, const float* fy, int n,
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

// bilerp_avx2() in blocks of 16 pixels: a planned block (detail::BilerpBlock, rows > 0) takes its
// four corner values from runs of 32 raw values of its rows by permutation; the others gather. Same
// values, same arithmetic: same bits. Returns how many pixels it did.
[[ESVO_AVX512_TARGET]] int bilerp_avx512(const std::int32_t* cell,
                                                                     const detail::BilerpBlock* blocks,
                                                                     const float* fx, const float* fy, int n,
                                                                     const float* tau, std::int32_t rw,
                                                                     float* dst) noexcept {
  const __m512i one = _mm512_set1_epi32(1), minus_one = _mm512_set1_epi32(-1), vrw = _mm512_set1_epi32(rw);
  const __m512 zero = _mm512_setzero_ps();
  int q = 0;
  for (int i = 0; q + detail::kBilerpBlock <= n; ++i, q += detail::kBilerpBlock) {
    const __m512i c = _mm512_loadu_si512(cell + q);
    const detail::BilerpBlock& blk = blocks[i];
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
[[ESVO_AVX512_TARGET]] int nearest_avx512(const std::int32_t* index, const detail::BilerpBlock* blocks, int n,
                                          const float* tau, std::int32_t rw, float* dst) noexcept {
  const __m512i minus_one = _mm512_set1_epi32(-1), vrw = _mm512_set1_epi32(rw);
  const __m512 zero = _mm512_setzero_ps();
  int q = 0;
  for (int i = 0; q + detail::kBilerpBlock <= n; ++i, q += detail::kBilerpBlock) {
    const __m512i c = _mm512_loadu_si512(index + q);
    const detail::BilerpBlock& blk = blocks[i];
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

#undef ESVO_AVX512_TARGET
#pragma GCC diagnostic pop

bool cpu_has_avx512_tau() noexcept {
  return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("avx512f") &&
         __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl");
}
#endif

}  // namespace

namespace {
// The fastest kernels this CPU runs.
detail::SurfaceIsa best_isa() noexcept {
  using detail::SurfaceIsa;
  for (const SurfaceIsa isa : {SurfaceIsa::Avx512, SurfaceIsa::Avx2}) {
    if (detail::surface_isa_available(isa)) return isa;
  }
  return SurfaceIsa::Scalar;
}
}  // namespace

double zncc(const float* a, const float* b, int n) noexcept {
  if (n <= 0) return 0.0;
  double ma = 0.0, mb = 0.0;
  for (int i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (int i = 0; i < n; ++i) {
    const double da = a[i] - ma;
    const double db = b[i] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  const double flat = kFlatNorm * kFlatNorm * n;
  if (saa <= flat || sbb <= flat) return 0.0;
  return std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
}

bool normalize_patch(const float* in, int n, float* out) noexcept {
  if (n <= 0) return false;
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += in[i];
  mean /= n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) ss += (in[i] - mean) * (in[i] - mean);
  if (ss <= kFlatNorm * kFlatNorm * n) return false;
  const double inv = 1.0 / std::sqrt(ss);
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>((in[i] - mean) * inv);
  return true;
}

void box3(const float* in, int cols, int rows, float* out) noexcept {
  const int oc = cols - 2;
  for (int r = 0; r + 2 < rows; ++r) {
    const float* a = in + static_cast<std::ptrdiff_t>(r) * cols;
    const float* b = a + cols;
    const float* c = b + cols;
    for (int q = 0; q < oc; ++q) {
      const float s = a[q] + a[q + 1] + a[q + 2] + b[q] + b[q + 1] + b[q + 2] + c[q] + c[q + 1] + c[q + 2];
      out[static_cast<std::ptrdiff_t>(r) * oc + q] = s * (1.0F / 9.0F);
    }
  }
}

namespace detail {

bool surface_isa_available(SurfaceIsa isa) noexcept {
  switch (isa) {
    case SurfaceIsa::Scalar:
      return true;
#if defined(ESVO_TAU_SIMD)
    case SurfaceIsa::Avx2:
      return __builtin_cpu_supports("avx2");
    case SurfaceIsa::Avx512:
      return cpu_has_avx512_tau();
#endif
    default:
      return false;
  }
}

float tau_of_age(std::int64_t dt, bool valid, double inv_decay, const float* table) noexcept {
  constexpr double kLimit = static_cast<double>(kExpRange) * kExpSteps;
  const double x = static_cast<double>(dt) * inv_decay * kExpSteps;
  const double xc = std::min(x, kLimit);  // table index <= kLimit (the table has kLimit + 2 entries)
  const int k = static_cast<int>(xc);     // = the size_t conversion of tau_raw(), without its branches
  const float frac = static_cast<float>(xc - static_cast<double>(k));
  const auto i = static_cast<std::size_t>(k);
  const float value = table[i] + frac * (table[i + 1] - table[i]);
  // value * 1 = value, value * 0 = +0 (what tau_raw() returns): a select the compiler keeps branch-free
  return value * static_cast<float>(valid & (x < kLimit));
}

void raw_tau_row(SurfaceIsa isa, const std::int64_t* t_last, std::size_t n, std::int64_t t_us, double inv_decay,
                 const float* table, float* out) noexcept {
  std::size_t k = 0;
#if defined(ESVO_TAU_SIMD)
  if (isa == SurfaceIsa::Avx512) k = raw_tau_avx512(t_last, n, t_us, inv_decay, table, out);
#else
  (void)isa;
#endif
  for (; k < n; ++k) {
    const std::int64_t tl = std::max(t_last[2 * k], t_last[2 * k + 1]);
    out[k] = tau_of_age(std::max<std::int64_t>(t_us - tl, 0), true, inv_decay, table);
  }
}

void nearest_row(SurfaceIsa isa, const std::int32_t* index, const BilerpBlock* blocks, int n, const float* tau,
                 std::int32_t rw, float* dst) noexcept {
  int q = 0;
#if defined(ESVO_TAU_SIMD)
  if (isa == SurfaceIsa::Avx512) q = nearest_avx512(index, blocks, n, tau, rw, dst);
#else
  (void)isa;
  (void)blocks;
  (void)rw;
#endif
  for (; q < n; ++q) dst[q] = index[q] >= 0 ? tau[index[q]] : 0.0F;
}

void plan_bilerp_blocks(const std::int32_t* cell, int n, std::int32_t rw, std::size_t tau_size,
                        BilerpBlock* out) noexcept {
  for (int i = 0; (i + 1) * kBilerpBlock <= n; ++i) {
    const std::int32_t* c = cell + static_cast<std::ptrdiff_t>(i) * kBilerpBlock;
    BilerpBlock& blk = out[i];
    blk = BilerpBlock{};
    if (rw <= 0 || *std::min_element(c, c + kBilerpBlock) < 0) continue;
    int x0 = c[0] % rw, x1 = x0, y0 = c[0] / rw, y1 = y0;
    for (int k = 1; k < kBilerpBlock; ++k) {
      x0 = std::min(x0, c[k] % rw);
      x1 = std::max(x1, c[k] % rw);
      y0 = std::min(y0, c[k] / rw);
      y1 = std::max(y1, c[k] / rw);
    }
    const int rows = y1 - y0 + 1;
    const std::size_t base = static_cast<std::size_t>(y0) * static_cast<std::size_t>(rw) + static_cast<std::size_t>(x0);
    if (x1 - x0 > kBilerpRun - 2 || rows > kBilerpMaxRows ||
        base + static_cast<std::size_t>(rows) * static_cast<std::size_t>(rw) + kBilerpRun > tau_size) {
      continue;
    }
    blk.base = static_cast<std::int32_t>(base);
    blk.rows = static_cast<std::uint8_t>(rows);
    for (int k = 0; k < kBilerpBlock; ++k) {
      for (int r = 1; r < rows; ++r) {
        if (c[k] / rw >= y0 + r) blk.below[r - 1] = static_cast<std::uint16_t>(blk.below[r - 1] | (1U << k));
      }
    }
  }
}

void bilerp_row(SurfaceIsa isa, const std::int32_t* cell, const BilerpBlock* blocks, const float* fx,
                const float* fy, int n, const float* tau, std::int32_t rw, float* dst) noexcept {
  int q = 0;
#if defined(ESVO_TAU_SIMD)
  if (isa == SurfaceIsa::Avx512) q = bilerp_avx512(cell, blocks, fx, fy, n, tau, rw, dst);
  if (isa != SurfaceIsa::Scalar) q += bilerp_avx2(cell + q, fx + q, fy + q, n - q, tau, rw, dst + q);
#else
  (void)isa;
  (void)blocks;
#endif
  const auto w = static_cast<std::size_t>(rw);
  for (; q < n; ++q) {
    const std::int32_t c = cell[q];
    if (c < 0) {
      dst[q] = 0.0F;
      continue;
    }
    const float* p = tau + c;
    dst[q] = bilerp(p[0], p[1], p[w], p[w + 1], fx[q], fy[q]);
  }
}

}  // namespace detail

RectifiedTimeSurface::RectifiedTimeSurface(const RectificationLut& lut, SensorSize raw_size,
                                           const TimeSurfaceConfig& config)
    : rect_size_(lut.rect_size()),
      inv_decay_(1.0 / static_cast<double>(config.decay_us)),
      smooth_(config.smoothing == DescriptorSmoothing::Box3) {
  bilinear_ = config.sampling == TimeSurfaceSampling::Bilinear;
  raw_width_ = raw_size.width_px;
  ESVO_CHECK(lut.raw_size() == raw_size) << "rectification table for " << lut.raw_size().width_px << "x"
                                         << lut.raw_size().height_px << ", maps " << raw_size.width_px << "x"
                                         << raw_size.height_px;
  ESVO_CHECK(config.decay_us > 0) << "decay " << config.decay_us;
  exp_table_.resize(detail::kExpTableSize);
  for (std::size_t k = 0; k < exp_table_.size(); ++k) {
    exp_table_[k] = static_cast<float>(std::exp(-static_cast<double>(k) / kExpSteps));
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  cache_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0F);
  stamp_.assign(cache_.size(), 0U);
  tiles_x_ = (w + kTileW - 1) / kTileW;
  tiles_y_ = (h + kTileH - 1) / kTileH;
  const std::size_t tiles = static_cast<std::size_t>(tiles_x_) * static_cast<std::size_t>(tiles_y_);
  if (smooth_) tau_.assign(cache_.size(), 0.0F);
  value_.assign(cache_.size(), 0.0F);
  mean_.assign(cache_.size(), 0.0);
  ss_.assign(cache_.size(), 0.0);
  hsum_.assign(static_cast<std::size_t>(kTileH + 4) * kTileW, 0.0);
  hsq_.assign(hsum_.size(), 0.0);
  tau_stamp_.assign(tiles, 0U);
  value_stamp_.assign(tiles, 0U);
  window_stamp_.assign(tiles, 0U);
  raw_index_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), -1);
  if (bilinear_) {
    cell_index_.assign(raw_index_.size(), -1);
    cell_fx_.assign(raw_index_.size(), 0.0F);
    cell_fy_.assign(raw_index_.size(), 0.0F);
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float rx = lut.rect_to_raw_x(u, v);
      const float ry = lut.rect_to_raw_y(u, v);
      if (!std::isfinite(rx) || !std::isfinite(ry)) continue;
      if (bilinear_) {
        const double fx = std::floor(rx), fy = std::floor(ry);
        if (fx >= 0 && fy >= 0 && fx + 1 < raw_size.width_px && fy + 1 < raw_size.height_px) {
          const std::size_t j = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
          cell_index_[j] = static_cast<std::int32_t>(fy * raw_size.width_px + fx);
          cell_fx_[j] = static_cast<float>(rx - fx);
          cell_fy_[j] = static_cast<float>(ry - fy);
        }
      }
      const long x = std::lround(rx);
      const long y = std::lround(ry);
      if (x < 0 || y < 0 || x >= raw_size.width_px || y >= raw_size.height_px) continue;
      raw_index_[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] =
          static_cast<std::int32_t>(y * raw_size.width_px + x);
    }
  }
  // Raw rows read by each row of tiles (bilinear cells: rows r and r + 1), so that ensure_tau computes
  // the raw tau of those rows once per raw pixel (instead of once per rectified pixel, four times
  // for bilinear sampling) in long sequential runs, then reads it by rectified pixel.
  const std::vector<std::int32_t>& sample = bilinear_ ? cell_index_ : raw_index_;
  const int below = bilinear_ ? 1 : 0;
  cell_rows_.assign(static_cast<std::size_t>(tiles_y_), {raw_size.height_px, -1});
  for (int ty = 0; ty < tiles_y_; ++ty) {
    auto& [lo, hi] = cell_rows_[static_cast<std::size_t>(ty)];
    for (int v = ty * kTileH; v < std::min(h, (ty + 1) * kTileH); ++v) {
      for (int u = 0; u < w; ++u) {
        const std::int32_t c = sample[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
        if (c < 0) continue;
        lo = std::min(lo, c / raw_width_);
        hi = std::max(hi, c / raw_width_ + below);
      }
    }
  }
  // The raw tau of the whole raw image, computed row by row when first needed in a frame (rows
  // of tiles share raw rows), padded so that the blocks at the image's end can read their runs too.
  raw_tau_.assign(static_cast<std::size_t>(raw_size.height_px) * static_cast<std::size_t>(raw_width_) +
                      detail::kBilerpRun,
                  0.0F);
  raw_row_stamp_.assign(static_cast<std::size_t>(raw_size.height_px), 0U);
  blocks_per_row_ = w / detail::kBilerpBlock;
  cell_blocks_.assign(static_cast<std::size_t>(h) * static_cast<std::size_t>(blocks_per_row_), {});
  for (int v = 0; v < h; ++v) {
    detail::plan_bilerp_blocks(sample.data() + static_cast<std::ptrdiff_t>(v) * w, w, raw_width_, raw_tau_.size(),
                               cell_blocks_.data() + static_cast<std::ptrdiff_t>(v) * blocks_per_row_);
  }
}

float RectifiedTimeSurface::tau_raw(const ArcStarDetector& maps, std::int64_t t_us, std::size_t pixel) const noexcept {
  const std::int64_t tl = maps.t_latest(pixel);
  const std::int64_t dt = t_us > tl ? t_us - tl : 0;
  // exp(-x) from the table with linear interpolation (|error| < 2e-6); 0 beyond kExpRange.
  const double x = static_cast<double>(dt) * inv_decay_ * kExpSteps;
  if (!(x < kExpRange * kExpSteps)) return 0.0F;
  const auto k = static_cast<std::size_t>(x);
  const float frac = static_cast<float>(x - static_cast<double>(k));
  return exp_table_[k] + frac * (exp_table_[k + 1] - exp_table_[k]);
}

float RectifiedTimeSurface::tau(const ArcStarDetector& maps, std::int64_t t_us, std::size_t j) const noexcept {
  if (bilinear_) {
    const std::int32_t c = cell_index_[j];
    if (c < 0) return 0.0F;
    const auto p = static_cast<std::size_t>(c);
    const auto rw = static_cast<std::size_t>(raw_width_);
    const float fx = cell_fx_[j], fy = cell_fy_[j];
    return bilerp(tau_raw(maps, t_us, p), tau_raw(maps, t_us, p + 1), tau_raw(maps, t_us, p + rw),
                  tau_raw(maps, t_us, p + rw + 1), fx, fy);
  }
  const std::int32_t i = raw_index_[j];
  return i >= 0 ? tau_raw(maps, t_us, static_cast<std::size_t>(i)) : 0.0F;
}

void RectifiedTimeSurface::begin_frame(const ArcStarDetector& maps, std::int64_t t_us) const {
  if (frame_maps_ == &maps && frame_generation_ == maps.generation() && frame_t_ == t_us && frame_ != 0) return;
  frame_maps_ = &maps;
  frame_generation_ = maps.generation();
  frame_t_ = t_us;
  if (++frame_ == 0) {  // wrapped: forget every stamp
    std::fill(tau_stamp_.begin(), tau_stamp_.end(), 0U);
    std::fill(value_stamp_.begin(), value_stamp_.end(), 0U);
    std::fill(window_stamp_.begin(), window_stamp_.end(), 0U);
    std::fill(raw_row_stamp_.begin(), raw_row_stamp_.end(), 0U);
    frame_ = 1;
  }
}

// tau of the tile's pixels (the unsmoothed layer; with smoothing off it is the value layer itself).
void RectifiedTimeSurface::ensure_tau(int tx, int ty) const {
  const std::size_t tile = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (tau_stamp_[tile] == frame_) return;
  tau_stamp_[tile] = frame_;
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_end = std::min(w, (tx + 1) * kTileW), v_end = std::min(h, (ty + 1) * kTileH);
  float* dst = smooth_ ? tau_.data() : value_.data();
  const ArcStarDetector& maps = *frame_maps_;
  const std::int64_t t_us = frame_t_;
  // tau of the raw rows under this row of tiles, once per raw pixel; then tau()'s sampling of them.
  const auto [lo, hi] = cell_rows_[static_cast<std::size_t>(ty)];
  if (lo > hi) {
    for (int v = ty * kTileH; v < v_end; ++v) {
      std::fill(dst + static_cast<std::ptrdiff_t>(v) * w + tx * kTileW, dst + static_cast<std::ptrdiff_t>(v) * w + u_end, 0.0F);
    }
    return;
  }
  const auto rw = static_cast<std::size_t>(raw_width_);
  static const detail::SurfaceIsa kIsa = best_isa();
  for (int r = lo; r <= hi;) {
    if (raw_row_stamp_[static_cast<std::size_t>(r)] == frame_) {
      ++r;
      continue;
    }
    int r_end = r;  // the run of rows [r, r_end] not yet computed in this frame
    while (r_end + 1 <= hi && raw_row_stamp_[static_cast<std::size_t>(r_end + 1)] != frame_) ++r_end;
    for (int q = r; q <= r_end; ++q) raw_row_stamp_[static_cast<std::size_t>(q)] = frame_;
    const std::size_t first = static_cast<std::size_t>(r) * rw;
    const std::size_t n = static_cast<std::size_t>(r_end - r + 1) * rw;
    detail::raw_tau_row(kIsa, maps.t_last_data() + 2 * first, n, t_us, inv_decay_, exp_table_.data(),
                        raw_tau_.data() + first);
    r = r_end + 1;
  }
  const int u0 = tx * kTileW;  // a multiple of kBilerpBlock: the tile's blocks are the row's
  for (int v = ty * kTileH; v < v_end; ++v) {
    const std::size_t j0 = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
    const detail::BilerpBlock* blocks =
        cell_blocks_.data() + static_cast<std::ptrdiff_t>(v) * blocks_per_row_ + u0 / detail::kBilerpBlock;
    if (bilinear_) {
      detail::bilerp_row(kIsa, cell_index_.data() + j0, blocks, cell_fx_.data() + j0, cell_fy_.data() + j0,
                         u_end - u0, raw_tau_.data(), static_cast<std::int32_t>(rw), dst + j0);
    } else {
      detail::nearest_row(kIsa, raw_index_.data() + j0, blocks, u_end - u0, raw_tau_.data(),
                          static_cast<std::int32_t>(rw), dst + j0);
    }
  }
}

// Values of the tile: box3 of tau (the 3x3 sum in box3's order, times 1/9) where the 3x3 lies inside
// the image (0 on the image border, which no descriptor reads), else tau itself.
// Compiled for AVX-512 CPUs too (16 pixels per vector instead of SSE's 4; the same float additions
// per pixel in the same order: bit-identical).
[[gnu::target_clones("arch=x86-64-v4", "default")]]
void RectifiedTimeSurface::ensure_values(int tx, int ty) const {
  const std::size_t tile = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (value_stamp_[tile] == frame_) return;
  value_stamp_[tile] = frame_;
  if (!smooth_) {
    ensure_tau(tx, ty);
    return;
  }
  for (int y = std::max(0, ty - 1); y <= std::min(tiles_y_ - 1, ty + 1); ++y) {
    for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) ensure_tau(x, y);
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_beg = std::max(1, tx * kTileW), u_end = std::min(w - 1, (tx + 1) * kTileW);
  const int v_beg = std::max(1, ty * kTileH), v_end = std::min(h - 1, (ty + 1) * kTileH);
  for (int v = v_beg; v < v_end; ++v) {
    const float* a = tau_.data() + static_cast<std::ptrdiff_t>(v - 1) * w - 1;
    const float* b = a + w;
    const float* c = b + w;
    float* o = value_.data() + static_cast<std::ptrdiff_t>(v) * w;
    for (int q = u_beg; q < u_end; ++q) {
      const float sum = a[q] + a[q + 1] + a[q + 2] + b[q] + b[q + 1] + b[q + 2] + c[q] + c[q + 1] + c[q + 2];
      o[q] = sum * (1.0F / 9.0F);
    }
  }
}

// Window statistics of the tile's centres (those whose 5x5 window lies inside the image): the mean
// and the sum of squared deviations sum(x^2) - sum(x) * mean, as BlockScorer computed them.
// Compiled for AVX-512 CPUs and the baseline (refine_lk_strided in matching.cpp: bit-identical
// results): the sums vectorise over 8 window centres instead of 2.
[[gnu::target_clones("arch=x86-64-v4", "default")]]
void RectifiedTimeSurface::ensure_windows(int tx, int ty) const {
  const std::size_t tile = static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (window_stamp_[tile] == frame_) return;
  window_stamp_[tile] = frame_;
  for (int y = std::max(0, ty - 1); y <= std::min(tiles_y_ - 1, ty + 1); ++y) {
    for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) ensure_values(x, y);
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_beg = std::max(kPatchRadius, tx * kTileW), u_end = std::min(w - kPatchRadius, (tx + 1) * kTileW);
  const int v_beg = std::max(kPatchRadius, ty * kTileH), v_end = std::min(h - kPatchRadius, (ty + 1) * kTileH);
  if (u_beg >= u_end || v_beg >= v_end) return;
  const int n = u_end - u_beg;
  // Row sums over the 5 values centred at u of rows v_beg - 2 .. v_end + 1 (a block scan's hsum).
  for (int y = v_beg - kPatchRadius; y < v_end + kPatchRadius; ++y) {
    const float* row = value_.data() + static_cast<std::ptrdiff_t>(y) * w + (u_beg - kPatchRadius);
    double* hs = hsum_.data() + static_cast<std::ptrdiff_t>(y - (v_beg - kPatchRadius)) * kTileW;
    double* hq = hsq_.data() + static_cast<std::ptrdiff_t>(y - (v_beg - kPatchRadius)) * kTileW;
    for (int q = 0; q < n; ++q) {
      double a = 0.0, b = 0.0;
      for (int k = 0; k < kPatchSide; ++k) {
        a += row[q + k];
        b += static_cast<double>(row[q + k]) * row[q + k];
      }
      hs[q] = a;
      hq[q] = b;
    }
  }
  for (int v = v_beg; v < v_end; ++v) {
    const std::ptrdiff_t r = v - v_beg;  // hsum row of the window's top row
    double* mean = mean_.data() + static_cast<std::ptrdiff_t>(v) * w + u_beg;
    double* sq_dev = ss_.data() + static_cast<std::ptrdiff_t>(v) * w + u_beg;
    for (int q = 0; q < n; ++q) {
      double a = 0.0, b = 0.0;
      for (int k = 0; k < kPatchSide; ++k) {
        a += hsum_[static_cast<std::size_t>((r + k) * kTileW + q)];
        b += hsq_[static_cast<std::size_t>((r + k) * kTileW + q)];
      }
      const double m = a / kPatchSize;
      mean[q] = m;
      sq_dev[q] = b - a * m;
    }
  }
}

SurfaceView RectifiedTimeSurface::values(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                         int v_hi) const {
  begin_frame(maps, t_us);
  for (int ty = v_lo / kTileH; ty <= v_hi / kTileH; ++ty) {
    for (int tx = u_lo / kTileW; tx <= u_hi / kTileW; ++tx) ensure_values(tx, ty);
  }
  return view();
}

SurfaceView RectifiedTimeSurface::windows(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                          int v_hi) const {
  begin_frame(maps, t_us);
  for (int ty = v_lo / kTileH; ty <= v_hi / kTileH; ++ty) {
    for (int tx = u_lo / kTileW; tx <= u_hi / kTileW; ++tx) ensure_windows(tx, ty);
  }
  return view();
}

void RectifiedTimeSurface::sample(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols,
                                  int rows, float* out) const noexcept {
  if (cache_maps_ != &maps || cache_generation_ != maps.generation() || cache_t_ != t_us || stamp_now_ == 0) {
    cache_maps_ = &maps;
    cache_generation_ = maps.generation();
    cache_t_ = t_us;
    if (++stamp_now_ == 0) {  // wrapped: forget every stamp
      std::fill(stamp_.begin(), stamp_.end(), 0U);
      stamp_now_ = 1;
    }
  }
  const int w = rect_size_.width_px;
  for (int r = 0; r < rows; ++r) {
    const std::size_t base = static_cast<std::size_t>(v0 + r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
    float* o = out + static_cast<std::ptrdiff_t>(r) * cols;
    for (int q = 0; q < cols; ++q) {
      const std::size_t j = base + static_cast<std::size_t>(q);
      if (stamp_[j] == stamp_now_) {
        o[q] = cache_[j];
        continue;
      }
      const float value = tau(maps, t_us, j);
      cache_[j] = value;
      stamp_[j] = stamp_now_;
      o[q] = value;
    }
  }
}

void RectifiedTimeSurface::block(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols,
                                 int rows, std::vector<float>* scratch, std::vector<float>* out) const {
  out->resize(static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows));
  if (!smooth_) {
    sample(maps, t_us, u0, v0, cols, rows, out->data());
    return;
  }
  scratch->resize(static_cast<std::size_t>(cols + 2) * static_cast<std::size_t>(rows + 2));
  sample(maps, t_us, u0 - 1, v0 - 1, cols + 2, rows + 2, scratch->data());
  box3(scratch->data(), cols + 2, rows + 2, out->data());
}

bool RectifiedTimeSurface::descriptor(const ArcStarDetector& maps, std::int64_t t_us, int uc, int vc,
                                      Descriptor* out, RawPatch* raw_out) const {
  const int m = margin();
  if (uc - m < 0 || vc - m < 0 || uc + m >= rect_size_.width_px || vc + m >= rect_size_.height_px) return false;
  const SurfaceView sv = values(maps, t_us, uc - kPatchRadius, vc - kPatchRadius, uc + kPatchRadius, vc + kPatchRadius);
  std::array<float, kPatchSize> patch{};
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = sv.at(uc - kPatchRadius, vc - kPatchRadius + r);
    std::copy(row, row + kPatchSide, patch.begin() + r * kPatchSide);
  }
  if (raw_out != nullptr) *raw_out = patch;
  return normalize_patch(patch.data(), kPatchSize, out->data());
}

}  // namespace esvo::frontend
