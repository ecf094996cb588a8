#include "esvo/frontend/matching.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

#include <Eigen/Cholesky>

#if defined(__GNUC__) && defined(__x86_64__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "esvo/common/check.hpp"

namespace esvo::frontend {

DisparityRange disparity_range(const RectifiedStereoCamera& cam, const StereoMatchConfig& config) noexcept {
  const double fb = cam.f * cam.baseline_m;
  return {fb / config.max_depth_m, fb / config.min_depth_m};
}

// --- FeatureSelector ------------------------------------------------------------------------------

FeatureSelector::FeatureSelector(SensorSize rect_size, const FeatureConfig& config)
    : size_(rect_size),
      radius_(config.dedup_radius_px),
      cell_px_(std::max(1.0, config.dedup_radius_px)),
      bucket_px_(config.bucket_size_px),
      max_per_bucket_(config.max_per_bucket) {
  ESVO_CHECK(rect_size.width_px > 0 && rect_size.height_px > 0) << "empty rectified image";
  ESVO_CHECK(bucket_px_ > 0 && max_per_bucket_ > 0) << "bucketing " << bucket_px_ << " " << max_per_bucket_;
  cells_x_ = static_cast<int>(std::ceil(rect_size.width_px / cell_px_)) + 1;
  cells_y_ = static_cast<int>(std::ceil(rect_size.height_px / cell_px_)) + 1;
  head_.assign(static_cast<std::size_t>(cells_x_) * static_cast<std::size_t>(cells_y_), -1);
  buckets_x_ = (rect_size.width_px + bucket_px_ - 1) / bucket_px_;
  buckets_y_ = (rect_size.height_px + bucket_px_ - 1) / bucket_px_;
  bucket_count_.assign(static_cast<std::size_t>(buckets_x_) * static_cast<std::size_t>(buckets_y_), 0);
}

void FeatureSelector::clear() {
  for (const std::int32_t c : touched_) head_[static_cast<std::size_t>(c)] = -1;
  touched_.clear();
  next_.clear();
  points_.clear();
  std::fill(bucket_count_.begin(), bucket_count_.end(), std::uint16_t{0});
}

int FeatureSelector::cell_of(const Vec2& p, int* cx, int* cy) const noexcept {
  *cx = std::clamp(static_cast<int>(std::floor(p.x() / cell_px_)), 0, cells_x_ - 1);
  *cy = std::clamp(static_cast<int>(std::floor(p.y() / cell_px_)), 0, cells_y_ - 1);
  return *cy * cells_x_ + *cx;
}

int FeatureSelector::bucket_of(const Vec2& p) const noexcept {
  const int bx = std::clamp(static_cast<int>(std::floor(p.x() / bucket_px_)), 0, buckets_x_ - 1);
  const int by = std::clamp(static_cast<int>(std::floor(p.y() / bucket_px_)), 0, buckets_y_ - 1);
  return by * buckets_x_ + bx;
}

bool FeatureSelector::admits(const Vec2& p, bool bucketing) const noexcept {
  if (bucketing && bucket_count_[static_cast<std::size_t>(bucket_of(p))] >= max_per_bucket_) return false;
  if (radius_ <= 0.0) return true;
  int cx = 0, cy = 0;
  (void)cell_of(p, &cx, &cy);
  const double r2 = radius_ * radius_;
  for (int y = std::max(0, cy - 1); y <= std::min(cells_y_ - 1, cy + 1); ++y) {
    for (int x = std::max(0, cx - 1); x <= std::min(cells_x_ - 1, cx + 1); ++x) {
      for (std::int32_t i = head_[static_cast<std::size_t>(y * cells_x_ + x)]; i >= 0;
           i = next_[static_cast<std::size_t>(i)]) {
        if ((points_[static_cast<std::size_t>(i)] - p).squaredNorm() <= r2) return false;
      }
    }
  }
  return true;
}

void FeatureSelector::accept(const Vec2& p) {
  auto& count = bucket_count_[static_cast<std::size_t>(bucket_of(p))];
  if (count < std::numeric_limits<std::uint16_t>::max()) ++count;
  int cx = 0, cy = 0;
  const int cell = cell_of(p, &cx, &cy);
  auto& head = head_[static_cast<std::size_t>(cell)];
  if (head < 0) touched_.push_back(cell);
  next_.push_back(head);
  head = static_cast<std::int32_t>(points_.size());
  points_.push_back(p);
}

// --- stereo matching ------------------------------------------------------------------------------

namespace {

constexpr double kFlatSs = kFlatWindowSs;  // matches normalize_patch's flat threshold

// ZNCC of a normalised descriptor with the 5x5 window whose top-left value is `w` (row stride `stride`).
double window_score(const Descriptor& d, const float* tl, std::ptrdiff_t stride) noexcept {
  float w[kPatchSize];
  double mean = 0.0;
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = tl + r * stride;
    for (int q = 0; q < kPatchSide; ++q) {
      w[r * kPatchSide + q] = row[q];
      mean += row[q];
    }
  }
  mean /= kPatchSize;
  double ss = 0.0, dot = 0.0;
  for (int i = 0; i < kPatchSize; ++i) {
    const double c = w[i] - mean;
    ss += c * c;
    dot += static_cast<double>(d[static_cast<std::size_t>(i)]) * c;
  }
  if (ss <= kFlatSs) return 0.0;
  return std::clamp(dot / std::sqrt(ss), -1.0, 1.0);
}

bool window_descriptor(const float* tl, std::ptrdiff_t stride, Descriptor* out, RawPatch* raw = nullptr) noexcept {
  float w[kPatchSize];
  for (int r = 0; r < kPatchSide; ++r) {
    for (int q = 0; q < kPatchSide; ++q) w[r * kPatchSide + q] = tl[r * stride + q];
  }
  if (raw != nullptr) std::copy(w, w + kPatchSize, raw->begin());
  return normalize_patch(w, kPatchSize, out->data());
}

// Minus the sum of squared differences between `raw` and the 5x5 window at `tl` (greater = better).
double window_neg_ssd(const RawPatch& raw, const float* tl, std::ptrdiff_t stride) noexcept {
  double ssd = 0.0;
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = tl + r * stride;
    for (int q = 0; q < kPatchSide; ++q) {
      const double d = static_cast<double>(row[q]) - raw[static_cast<std::size_t>(r * kPatchSide + q)];
      ssd += d * d;
    }
  }
  return -ssd;
}

// Dot products of a descriptor with the windows whose top-left values are tl + k, k in [0, n) (one
// row of candidates, row stride `stride`), each summed in the fixed order r, q. W windows per vector,
// each lane doing exactly the scalar sequence of IEEE float operations (no FMA: -ffp-contract=off),
// so the sums are bit-identical to the scalar ones whatever the vector width.
using FloatX4 = float __attribute__((vector_size(16)));
using FloatX8 = float __attribute__((vector_size(32)));

template <int W>
[[gnu::always_inline]] inline void window_dots_impl(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                                    float* out) noexcept {
  static_assert(W == 4 || W == 8);
  // (a vector_size depending on W is not reliable in GCC 12 templates: spelled out per width)
  using Lanes = std::conditional_t<W == 8, FloatX8, FloatX4>;
  static_assert(sizeof(Lanes) == W * sizeof(float));
  constexpr int kBlock = 4;  // independent accumulators (the sums are latency-bound)
  int k = 0;
  auto run = [&](auto count) {
    constexpr int kVectors = decltype(count)::value;
    Lanes acc[kVectors];
    for (int a = 0; a < kVectors; ++a) acc[a] = Lanes{};
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * stride + k;
      for (int q = 0; q < kPatchSide; ++q) {
        const float dq = d[r * kPatchSide + q];
        for (int a = 0; a < kVectors; ++a) {
          Lanes x;
          std::memcpy(&x, row + q + a * W, sizeof x);
          acc[a] += dq * x;
        }
      }
    }
    std::memcpy(out + k, acc, sizeof acc);
    k += kVectors * W;
  };
  while (k + kBlock * W <= n) run(std::integral_constant<int, kBlock>{});
  while (k + W <= n) run(std::integral_constant<int, 1>{});
  for (; k < n; ++k) {
    float dot = 0.0F;
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * stride + k;
      for (int q = 0; q < kPatchSide; ++q) dot += d[r * kPatchSide + q] * row[q];
    }
    out[k] = dot;
  }
}

void window_dots_sse(const float* d, const float* tl, std::ptrdiff_t stride, int n, float* out) noexcept {
  window_dots_impl<4>(d, tl, stride, n, out);
}

#if defined(__GNUC__) && defined(__x86_64__)
// 8 lanes where the CPU has AVX (chosen at run time: the build stays portable, the results equal).
[[gnu::target("avx")]] void window_dots_avx(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                            float* out) noexcept {
  window_dots_impl<8>(d, tl, stride, n, out);
}
#endif

#if defined(__GNUC__) && defined(__x86_64__)
// 16 lanes where the CPU has AVX-512, the last vector of a row masked (its lanes past n load 0 and
// are not stored; masked loads do not fault), so that no window is left to a scalar tail (rows of
// 13 or 25 windows had 5 or 1 of them). Each lane: the scalar sequence of float operations.
template <int kVectors>
[[gnu::target("avx512f"), gnu::always_inline]] inline void window_dots_avx512_run(const float* d, const float* tl,
                                                                                 std::ptrdiff_t stride, int n,
                                                                                 float* out) noexcept {
  __m512 acc[kVectors];
  __mmask16 mask[kVectors];
  for (int a = 0; a < kVectors; ++a) {
    acc[a] = _mm512_setzero_ps();
    const int lanes = std::min(16, n - 16 * a);
    mask[a] = lanes >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1U << lanes) - 1U);
  }
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = tl + r * stride;
    for (int q = 0; q < kPatchSide; ++q) {
      const __m512 dq = _mm512_set1_ps(d[r * kPatchSide + q]);
      for (int a = 0; a < kVectors; ++a) {
        acc[a] = _mm512_add_ps(acc[a], _mm512_mul_ps(dq, _mm512_maskz_loadu_ps(mask[a], row + q + 16 * a)));
      }
    }
  }
  for (int a = 0; a < kVectors; ++a) _mm512_mask_storeu_ps(out + 16 * a, mask[a], acc[a]);
}

[[gnu::target("avx512f")]] void window_dots_avx512(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                                   float* out) noexcept {
  int k = 0;
  for (; n - k > 48; k += 64) window_dots_avx512_run<4>(d, tl + k, stride, n - k, out + k);
  const int rest = n - k;
  if (rest > 32) {
    window_dots_avx512_run<3>(d, tl + k, stride, rest, out + k);
  } else if (rest > 16) {
    window_dots_avx512_run<2>(d, tl + k, stride, rest, out + k);
  } else if (rest > 0) {
    window_dots_avx512_run<1>(d, tl + k, stride, rest, out + k);
  }
}
#endif

using WindowDotsFn = void (*)(const float*, const float*, std::ptrdiff_t, int, float*) noexcept;

WindowDotsFn window_dots_kernel() noexcept {
#if defined(__GNUC__) && defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return window_dots_avx512;
  if (__builtin_cpu_supports("avx")) return window_dots_avx;
#endif
  return window_dots_sse;
}

// The candidate test of WindowScorer::offer_row, (ss > flat) & (num > 0) & (num^2 > bb * ss) with
// num = dot - mean * dsum, for windows [0, k) of a row in double lanes (the same IEEE operations as
// the scalar expression): bit i % 4 of group[i / 4] per window, *any if one is set. Returns k (a
// multiple of 4 or 8); the caller tests the rest.
using RowCandidatesFn = int (*)(const float*, const double*, const double*, double, double, int, std::uint8_t*,
                                bool*) noexcept;

int row_candidates_sse(const float* dots, const double* mean, const double* ss, double bb, double dsum, int n,
                       std::uint8_t* group, bool* any) noexcept {
  int k = 0;
#if defined(__SSE2__)
  const __m128d flat = _mm_set1_pd(kFlatWindowSs), zero = _mm_setzero_pd(), vb = _mm_set1_pd(bb),
                vd = _mm_set1_pd(dsum);
  int all = 0;
  for (; k + 3 < n; k += 4) {
    const __m128d q0 = _mm_loadu_pd(ss + k), q1 = _mm_loadu_pd(ss + k + 2);
    const __m128 f = _mm_loadu_ps(dots + k);
    const __m128d d0 = _mm_cvtps_pd(f), d1 = _mm_cvtps_pd(_mm_movehl_ps(f, f));
    const __m128d n0 = _mm_sub_pd(d0, _mm_mul_pd(_mm_loadu_pd(mean + k), vd));
    const __m128d n1 = _mm_sub_pd(d1, _mm_mul_pd(_mm_loadu_pd(mean + k + 2), vd));
    const __m128d c0 = _mm_and_pd(_mm_and_pd(_mm_cmpgt_pd(q0, flat), _mm_cmpgt_pd(n0, zero)),
                                  _mm_cmpgt_pd(_mm_mul_pd(n0, n0), _mm_mul_pd(vb, q0)));
    const __m128d c1 = _mm_and_pd(_mm_and_pd(_mm_cmpgt_pd(q1, flat), _mm_cmpgt_pd(n1, zero)),
                                  _mm_cmpgt_pd(_mm_mul_pd(n1, n1), _mm_mul_pd(vb, q1)));
    const int bits = _mm_movemask_pd(c0) | (_mm_movemask_pd(c1) << 2);
    group[k / 4] = static_cast<std::uint8_t>(bits);
    all |= bits;
  }
  *any = all != 0;
#else
  (void)dots, (void)mean, (void)ss, (void)bb, (void)dsum, (void)n, (void)group;
  *any = false;
#endif
  return k;
}

#if defined(__GNUC__) && defined(__x86_64__)
[[gnu::target("avx")]] int row_candidates_avx(const float* dots, const double* mean, const double* ss, double bb,
                                              double dsum, int n, std::uint8_t* group, bool* any) noexcept {
  const __m256d flat = _mm256_set1_pd(kFlatWindowSs), zero = _mm256_setzero_pd(), vb = _mm256_set1_pd(bb),
                vd = _mm256_set1_pd(dsum);
  int k = 0, all = 0;
  for (; k + 7 < n; k += 8) {
    const __m256d q0 = _mm256_loadu_pd(ss + k), q1 = _mm256_loadu_pd(ss + k + 4);
    const __m256d d0 = _mm256_cvtps_pd(_mm_loadu_ps(dots + k)), d1 = _mm256_cvtps_pd(_mm_loadu_ps(dots + k + 4));
    const __m256d n0 = _mm256_sub_pd(d0, _mm256_mul_pd(_mm256_loadu_pd(mean + k), vd));
    const __m256d n1 = _mm256_sub_pd(d1, _mm256_mul_pd(_mm256_loadu_pd(mean + k + 4), vd));
    const __m256d c0 = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(q0, flat, _CMP_GT_OQ), _mm256_cmp_pd(n0, zero, _CMP_GT_OQ)),
        _mm256_cmp_pd(_mm256_mul_pd(n0, n0), _mm256_mul_pd(vb, q0), _CMP_GT_OQ));
    const __m256d c1 = _mm256_and_pd(
        _mm256_and_pd(_mm256_cmp_pd(q1, flat, _CMP_GT_OQ), _mm256_cmp_pd(n1, zero, _CMP_GT_OQ)),
        _mm256_cmp_pd(_mm256_mul_pd(n1, n1), _mm256_mul_pd(vb, q1), _CMP_GT_OQ));
    const int b0 = _mm256_movemask_pd(c0), b1 = _mm256_movemask_pd(c1);
    group[k / 4] = static_cast<std::uint8_t>(b0);
    group[k / 4 + 1] = static_cast<std::uint8_t>(b1);
    all |= b0 | b1;
  }
  *any = all != 0;
  return k;
}
#endif

RowCandidatesFn row_candidates_kernel() noexcept {
#if defined(__GNUC__) && defined(__x86_64__)
  if (__builtin_cpu_supports("avx")) return row_candidates_avx;
#endif
  return row_candidates_sse;
}

// ZNCC of normalised descriptors with windows, fast and exact: the window means and sums of
// squares come from the surface memo (SurfaceView); per window only the float dot product with the
// descriptor remains (it has zero mean, so dot(d, w - mean) = dot(d, w) - mean * sum(d)), summed in
// the fixed order r, q (window_dots_impl).
class WindowScorer {
 public:
  WindowScorer(const Descriptor& d, const SurfaceView& sv) : d_(d), sv_(sv) {
    for (const float v : d) dsum_ += v;
  }
  // Dot product of the window centred at (u, v).
  [[nodiscard]] float dot(int u, int v) const noexcept {
    const float* tl = sv_.at(u - kPatchRadius, v - kPatchRadius);
    float dot = 0.0F;
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * sv_.stride;
      const float* dr = d_.data() + r * kPatchSide;
      for (int q = 0; q < kPatchSide; ++q) dot += dr[q] * row[q];
    }
    return dot;
  }
  // dots[u - u_lo] = dot(u, v) for u in [u_lo, u_hi].
  void dots(int v, int u_lo, int u_hi, float* out) const noexcept {
    static const WindowDotsFn kernel = window_dots_kernel();
    kernel(d_.data(), sv_.at(u_lo - kPatchRadius, v - kPatchRadius), sv_.stride, u_hi - u_lo + 1, out);
  }
  // The ZNCC of the window centred at (u, v) given its dot product (BlockScorer's formula).
  [[nodiscard]] double score(float dot, int u, int v) const noexcept {
    const std::ptrdiff_t i = sv_.index(u, v);
    const double ss = sv_.ss[i];
    if (ss <= kFlatSs) return 0.0;
    return std::clamp((static_cast<double>(dot) - sv_.mean[i] * dsum_) / std::sqrt(ss), -1.0, 1.0);
  }
  [[nodiscard]] double score(int u, int v) const noexcept { return score(dot(u, v), u, v); }
  // Offers the window to a running "first strict maximum" (best, *bu, *bv). Skips the square root
  // and division when the score cannot exceed a positive best: num <= 0, or num^2 <= best^2 * ss *
  // (1 - 1e-12), imply fl(num / fl(sqrt(ss))) < best (a few roundings of relative size 2^-53 each,
  // far below 1e-12), so the result is that of computing every score.
  void offer(float dot, int u, int v, double* best, int* bu, int* bv) const noexcept {
    const std::ptrdiff_t i = sv_.index(u, v);
    const double ss = sv_.ss[i];
    double s = 0.0;
    if (ss > kFlatSs) {
      const double num = static_cast<double>(dot) - sv_.mean[i] * dsum_;
      const double b = *best;
      if (b > 0.0 && (num <= 0.0 || num * num <= b * b * ss * (1.0 - 1e-12))) return;
      s = std::clamp(num / std::sqrt(ss), -1.0, 1.0);
    }
    if (s > *best) {
      *best = s;
      *bu = u;
      *bv = v;
    }
  }
  // The branch-free candidate test of the row's windows u_lo .. u_lo + n - 1 (n <= kMaxRowWindows)
  // against a score `b` > 0: bit k of group[k / 4] set iff window k may reach b (bound b^2 (1 - 1e-12),
  // as in offer()). Four windows per step in double lanes (the same IEEE operations as the scalar
  // tail). `group` must be zeroed; returns whether any bit is set.
  bool candidate_mask(const float* dots, int u_lo, int v, int n, double b, std::uint8_t* group) const noexcept {
    const double* mean = sv_.mean + sv_.index(u_lo, v);
    const double* ss = sv_.ss + sv_.index(u_lo, v);
    const double bb = b * b * (1.0 - 1e-12);
    const double dsum = dsum_;
    bool kept = false;
    static const RowCandidatesFn candidates = row_candidates_kernel();
    int k = candidates(dots, mean, ss, bb, dsum, n, group, &kept);
    for (; k < n; ++k) {
      const double num = static_cast<double>(dots[k]) - mean[k] * dsum;
      const bool c = (ss[k] > kFlatSs) & (num > 0.0) & (num * num > bb * ss[k]);
      group[static_cast<std::size_t>(k / 4)] |= static_cast<std::uint8_t>(c ? 1 << (k % 4) : 0);
      kept = kept || c;
    }
    return kept;
  }
  // offer() for the centres (u, v), u in [u_lo, u_hi], dots[u - u_lo], in increasing u (or decreasing
  // with `descending`). A window that cannot beat the best at the start of the row cannot beat the
  // running best either, so a row without a window that passes the (branch-free) test against that
  // best is skipped, the others are offered in order: same result as offering every window.
  void offer_row(const float* dots, int u_lo, int u_hi, int v, bool descending, double* best, int* bu,
                 int* bv) const {
    const int n = u_hi - u_lo + 1;
    const double b = *best;
    if (!(b > 0.0)) {
      for (int k = 0; k < n; ++k) {
        const int u = descending ? u_hi - k : u_lo + k;
        offer(dots[u - u_lo], u, v, best, bu, bv);
      }
      return;
    }
    // The candidates of the row (candidate_mask); only those are offered, in order (few once the best
    // is high). Rows longer than kMaxRowWindows are offered whole.
    std::array<std::uint8_t, kMaxRowWindows / 4> group{};
    if (n <= kMaxRowWindows && !candidate_mask(dots, u_lo, v, n, b, group.data())) return;
    for (int j = 0; j < n; ++j) {
      const int q = descending ? n - 1 - j : j;
      if (n <= kMaxRowWindows && (group[static_cast<std::size_t>(q / 4)] >> (q % 4) & 1) == 0) {
        if (group[static_cast<std::size_t>(q / 4)] == 0) j += descending ? q % 4 : 3 - q % 4;  // skip the group
        continue;
      }
      offer(dots[q], u_lo + q, v, best, bu, bv);
    }
  }
  // offer_row() for the grid centres u_lo + first + k step only (dots of the whole row [u_lo, u_hi]):
  // the same branch-free candidate test against the best at the start of the row, then the grid
  // windows that pass are offered in increasing u (or decreasing with `descending`).
  void offer_row_grid(const float* dots, int u_lo, int u_hi, int v, int first, int step, bool descending,
                      double* best, int* bu, int* bv) const {
    const int n = u_hi - u_lo + 1;
    if (first >= n) return;
    const int last = first + step * ((n - 1 - first) / step);
    const double b = *best;
    if (!(b > 0.0) || n > kMaxRowWindows) {
      for (int q = descending ? last : first; descending ? q >= first : q <= last; q += descending ? -step : step) {
        offer(dots[q], u_lo + q, v, best, bu, bv);
      }
      return;
    }
    std::array<std::uint8_t, kMaxRowWindows / 4> group{};
    if (!candidate_mask(dots, u_lo, v, n, b, group.data())) return;
    for (int q = descending ? last : first; descending ? q >= first : q <= last; q += descending ? -step : step) {
      if ((group[static_cast<std::size_t>(q / 4)] >> (q % 4) & 1) != 0) offer(dots[q], u_lo + q, v, best, bu, bv);
    }
  }
  // Whether a window centred at (u, v), u in [u_lo, u_hi] outside [skip_lo, skip_hi], has
  // score(dots[u - u_lo], u, v) >= thr, for thr > 0. The branch-free candidate test (with the bound
  // thr^2 (1 - 1e-12), as in offer()) only rules out windows whose score is below thr; the others
  // are scored exactly, so the answer is that of scoring every window.
  [[nodiscard]] bool any_at_least(const float* dots, int u_lo, int u_hi, int v, double thr, int skip_lo,
                                  int skip_hi) const noexcept {
    const int n = u_hi - u_lo + 1;
    if (n > kMaxRowWindows) {
      for (int k = 0; k < n; ++k) {
        const int u = u_lo + k;
        if (u >= skip_lo && u <= skip_hi) continue;
        if (score(dots[k], u, v) >= thr) return true;
      }
      return false;
    }
    std::array<std::uint8_t, kMaxRowWindows / 4> group{};
    if (!candidate_mask(dots, u_lo, v, n, thr, group.data())) return false;
    for (int g = 0; g < (n + 3) / 4; ++g) {
      for (unsigned bits = group[static_cast<std::size_t>(g)]; bits != 0; bits &= bits - 1) {
        const int q = 4 * g + __builtin_ctz(bits);
        const int u = u_lo + q;
        if (u >= skip_lo && u <= skip_hi) continue;
        if (score(dots[q], u, v) >= thr) return true;
      }
    }
    return false;
  }

 private:
  static constexpr int kMaxRowWindows = 256;
  const Descriptor& d_;
  const SurfaceView& sv_;
  double dsum_ = 0.0;
};

}  // namespace

namespace {

// x with H x = b for the symmetric positive semi-definite 4x4 H given by its upper triangle (row
// major: 00 01 02 03 11 12 13 22 23 33): an LDL^T factorisation without pivoting, unrolled. A pivot
// that is not above 1e-12 times its diagonal entry (a direction the data do not constrain) gets a
// zero step, as a pseudo-inverse would.
inline void solve_normal4(const std::array<double, 10>& h, const std::array<double, 4>& b,
                          std::array<double, 4>* x) noexcept {
  const double a[4][4] = {{h[0], h[1], h[2], h[3]}, {h[1], h[4], h[5], h[6]}, {h[2], h[5], h[7], h[8]},
                          {h[3], h[6], h[8], h[9]}};
  double l[4][4] = {};
  double d[4] = {};
  double inv_d[4] = {};
  for (int j = 0; j < 4; ++j) {
    double dj = a[j][j];
    for (int k = 0; k < j; ++k) dj -= l[j][k] * l[j][k] * d[k];
    d[j] = dj;
    const bool valid = dj > 1e-12 * std::abs(a[j][j]) && dj > 0.0;
    inv_d[j] = valid ? 1.0 / dj : 0.0;
    for (int i = j + 1; i < 4; ++i) {
      double v = a[i][j];
      for (int k = 0; k < j; ++k) v -= l[i][k] * l[j][k] * d[k];
      l[i][j] = v * inv_d[j];
    }
  }
  double y[4];
  for (int i = 0; i < 4; ++i) {
    double v = b[static_cast<std::size_t>(i)];
    for (int k = 0; k < i; ++k) v -= l[i][k] * y[k];
    y[i] = v;
  }
  for (int i = 3; i >= 0; --i) {
    double v = y[i] * inv_d[i];
    for (int k = i + 1; k < 4; ++k) v -= l[k][i] * (*x)[static_cast<std::size_t>(k)];
    (*x)[static_cast<std::size_t>(i)] = v;
  }
}

// LK's per-sample arrays: the 25 samples padded to kLkLanes (7 vectors of 4 doubles) with zeros.
using DoubleX4 = double __attribute__((vector_size(32)));
constexpr int kLkLanes = 28;
constexpr int kLkVectors = kLkLanes / 4;

[[gnu::always_inline]] inline double lane_sum(DoubleX4 v) noexcept { return (v[0] + v[1]) + (v[2] + v[3]); }

// Compiled twice, chosen at load time: for AVX-512 CPUs (x86-64-v4) and the baseline. The same C++
// and -ffp-contract=off, no fast-math: GCC keeps every IEEE operation and its order whatever the
// instruction set, so the results are bit-identical (only the instruction selection differs).
[[gnu::target_clones("arch=x86-64-v4", "default")]]
bool refine_lk_strided(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0,
                       int r0, bool two_d, Vec2* shift, int max_iterations = kLkMaxIterations,
                       double min_step_px = kLkMinStepPx) noexcept {
  if (q0 - 2 < 0 || q0 + kPatchSide + 2 > cols) return false;
  if (two_d && (r0 - 2 < 0 || r0 + kPatchSide + 2 > rows)) return false;
  if (!two_d && (r0 < 0 || r0 + kPatchSide > rows)) return false;
  // The descriptor and a mask of the real samples, padded.
  alignas(32) double d[kLkLanes] = {};
  alignas(32) double mask[kLkLanes] = {};
  for (int k = 0; k < kPatchSize; ++k) {
    d[k] = static_cast<double>(desc[static_cast<std::size_t>(k)]);
    mask[k] = 1.0;
  }
  DoubleX4 sum_d_v{};
  for (int v = 0; v < kLkVectors; ++v) {
    DoubleX4 x;
    std::memcpy(&x, d + 4 * v, sizeof x);
    sum_d_v += x;
  }
  const double sum_d = lane_sum(sum_d_v);
  double px = 0.0, py = 0.0;
  for (int it = 0; it < max_iterations; ++it) {
    const int ix = static_cast<int>(std::floor(px)), iy = static_cast<int>(std::floor(py));
    const double fx = px - ix, fy = py - iy;
    const double ofx = 1 - fx, ofy = 1 - fy;
    // Samples and gradients on the 5x5 grid shifted by (px, py): bilinear value, analytic
    // derivative of the bilinear interpolant.
    alignas(32) double I[kLkLanes] = {}, gx[kLkLanes] = {}, gy[kLkLanes] = {};
    const bool lower = two_d || fy > 0.0;  // else the rows below are not read (v01 = v00, v11 = v10)
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row0 = block + (r0 + r + iy) * stride + q0 + ix;
      const float* row1 = lower ? row0 + stride : row0;
      double top[kPatchSide + 1], bottom[kPatchSide + 1];
      for (int q = 0; q <= kPatchSide; ++q) {
        top[q] = static_cast<double>(row0[q]);
        bottom[q] = static_cast<double>(row1[q]);
      }
      for (int q = 0; q < kPatchSide; ++q) {
        const double v00 = top[q], v10 = top[q + 1], v01 = bottom[q], v11 = bottom[q + 1];
        const int k = r * kPatchSide + q;
        I[k] = ofy * (ofx * v00 + fx * v10) + fy * (ofx * v01 + fx * v11);
        gx[k] = ofy * (v10 - v00) + fy * (v11 - v01);
        gy[k] = ofx * (v01 - v00) + fx * (v11 - v10);
      }
    }
    // Sums over the samples (4 lanes, then across): with c = I - mean, the gain a and offset b of
    // the photometric model in closed form, and J = (a gx, a gy (0 in 1D), c, 1):
    //   H = [a^2 Sxx, a^2 Sxy, a Sxc, a Sx; ., a^2 Syy, a Syc, a Sy; ., ., Scc, Sc; ., ., ., 25],
    //   g = J res with res = a c - d: (a (a Sxc - Sxd), a (a Syc - Syd), a Scc - Scd, a Sc - Sd).
    DoubleX4 s_i{};
    for (int v = 0; v < kLkVectors; ++v) {
      DoubleX4 x;
      std::memcpy(&x, I + 4 * v, sizeof x);
      s_i += x;
    }
    const double mean_i = lane_sum(s_i) / kPatchSize;
    DoubleX4 s_cc{}, s_cd{}, s_c{}, s_xx{}, s_xy{}, s_yy{}, s_xc{}, s_yc{}, s_x{}, s_y{}, s_xd{}, s_yd{};
    for (int v = 0; v < kLkVectors; ++v) {
      DoubleX4 iv, xv, yv, dv, mv;
      std::memcpy(&iv, I + 4 * v, sizeof iv);
      std::memcpy(&xv, gx + 4 * v, sizeof xv);
      std::memcpy(&yv, gy + 4 * v, sizeof yv);
      std::memcpy(&dv, d + 4 * v, sizeof dv);
      std::memcpy(&mv, mask + 4 * v, sizeof mv);
      const DoubleX4 c = (iv - mean_i) * mv;
      s_cc += c * c;
      s_cd += c * dv;
      s_c += c;
      s_xx += xv * xv;
      s_xc += xv * c;
      s_x += xv;
      s_xd += xv * dv;
      s_xy += xv * yv;
      s_yy += yv * yv;
      s_yc += yv * c;
      s_y += yv;
      s_yd += yv * dv;
    }
    const double sii = lane_sum(s_cc), sid = lane_sum(s_cd);
    if (sii <= 1e-12 || sid <= 0.0) return false;
    const double a = sid / sii, aa = a * a;
    const double sxc = lane_sum(s_xc), sc = lane_sum(s_c);
    std::array<double, 10> H{aa * lane_sum(s_xx), 0.0, a * sxc, a * lane_sum(s_x), 1.0, 0.0, 0.0, sii, sc,
                             static_cast<double>(kPatchSize)};
    std::array<double, 4> g{a * (a * sxc - lane_sum(s_xd)), 0.0, a * sii - sid, a * sc - sum_d};
    if (two_d) {
      const double syc = lane_sum(s_yc);
      H[1] = aa * lane_sum(s_xy);
      H[4] = aa * lane_sum(s_yy);
      H[5] = a * syc;
      H[6] = a * lane_sum(s_y);
      g[1] = a * (a * syc - lane_sum(s_yd));
    }
    std::array<double, 4> delta{};
    solve_normal4(H, {-g[0], -g[1], -g[2], -g[3]}, &delta);
    if (!std::isfinite(delta[0]) || !std::isfinite(delta[1])) return false;
    px += delta[0];
    py += two_d ? delta[1] : 0.0;
    if (std::abs(px) > 1.0 || std::abs(py) > 1.0) return false;
    if (std::abs(delta[0]) + std::abs(delta[1]) < min_step_px) break;
  }
  *shift = Vec2(px, py);
  return true;
}

bool refine_lk_raw_strided(const RawPatch& raw, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0,
                           int r0, Vec2* shift, int max_iterations = kLkMaxIterations,
                           double min_step_px = kLkMinStepPx) noexcept {
  if (q0 - 2 < 0 || q0 + kPatchSide + 2 > cols || r0 - 2 < 0 || r0 + kPatchSide + 2 > rows) return false;
  auto at = [&](int q, int r) { return static_cast<double>(block[r * stride + q]); };
  double px = 0.0, py = 0.0;
  for (int it = 0; it < max_iterations; ++it) {
    const int ix = static_cast<int>(std::floor(px)), iy = static_cast<int>(std::floor(py));
    const double fx = px - ix, fy = py - iy;
    Eigen::Matrix2d H = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (int r = 0; r < kPatchSide; ++r) {
      for (int q = 0; q < kPatchSide; ++q) {
        const int qq = q0 + q + ix, rr = r0 + r + iy;
        const double v00 = at(qq, rr), v10 = at(qq + 1, rr), v01 = at(qq, rr + 1), v11 = at(qq + 1, rr + 1);
        const double value = (1 - fy) * ((1 - fx) * v00 + fx * v10) + fy * ((1 - fx) * v01 + fx * v11);
        const Eigen::Vector2d J((1 - fy) * (v10 - v00) + fy * (v11 - v01), (1 - fx) * (v01 - v00) + fx * (v11 - v10));
        const double res = value - static_cast<double>(raw[static_cast<std::size_t>(r * kPatchSide + q)]);
        H += J * J.transpose();
        g += J * res;
      }
    }
    if (!(H.determinant() > 1e-12)) return false;
    const Eigen::Vector2d delta = H.ldlt().solve(-g);
    if (!delta.allFinite()) return false;
    px += delta(0);
    py += delta(1);
    if (std::abs(px) > 1.0 || std::abs(py) > 1.0) return false;
    if (std::abs(delta(0)) + std::abs(delta(1)) < min_step_px) break;
  }
  *shift = Vec2(px, py);
  return true;
}

}  // namespace

bool refine_lk(const Descriptor& desc, const float* block, int cols, int rows, int q0, int r0, bool two_d,
               Vec2* shift) noexcept {
  return refine_lk_strided(desc, block, cols, cols, rows, q0, r0, two_d, shift);
}

bool refine_lk_raw(const RawPatch& raw, const float* block, int cols, int rows, int q0, int r0, Vec2* shift) noexcept {
  return refine_lk_raw_strided(raw, block, cols, cols, rows, q0, r0, shift);
}

namespace {

// The first point c + s i (i integer) at or above lo.
int grid_start(int c, int lo, int s) noexcept {
  const int diff = lo - c;
  const int i = diff >= 0 ? (diff + s - 1) / s : -((-diff) / s);
  return c + s * i;
}

// The search bounds and integer winner of a dense row match.
struct DenseRowSearch {
  int uc = 0, vc = 0, d_lo = 0, d_hi = 0, v_lo = 0, v_hi = 0, best_d = 0, best_v = 0;
};

// The sub-pixel disparity of an integer dense row match (search bounds and winner in `p`).
double dense_row_disparity(const Descriptor& desc, const DenseRowSearch& p, double best, const SurfaceView& sv,
                           const WindowScorer& scorer, const StereoMatchConfig& config) noexcept {
  const int uc = p.uc, d_lo = p.d_lo, d_hi = p.d_hi, best_d = p.best_d, best_v = p.best_v;
  const int u0 = uc - d_hi - kPatchRadius;
  const int v0 = p.v_lo - kPatchRadius;
  // The block of (smoothed) values covering every candidate window (LK's bounds).
  const int cols = (d_hi - d_lo) + kPatchSide;
  const int rows = (p.v_hi - p.v_lo) + kPatchSide;
  double d_sub = best_d;
  Vec2 shift;
  const float* block = sv.at(u0, v0);
  if (config.subpixel && config.subpixel_method == SubpixelMethod::Lk &&
      refine_lk_strided(desc, block, sv.stride, cols, rows, (uc - best_d - kPatchRadius) - u0,
                        (best_v - kPatchRadius) - v0, /*two_d=*/false, &shift, config.lk_max_iterations,
                        config.lk_min_step_px)) {
    d_sub = best_d - shift.x();  // the right window moved by +dx: disparity shrinks
  } else if (config.subpixel && best_d > d_lo && best_d < d_hi) {
    const double sm = scorer.score(uc - (best_d - 1), best_v), s0 = best, sp = scorer.score(uc - (best_d + 1), best_v);
    const double denom = sm - 2.0 * s0 + sp;
    if (denom < 0.0) d_sub = best_d + std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5);
  }
  return d_sub;
}

}  // namespace

std::optional<StereoFeature> match_dense_row(const FeaturePoint& left, std::uint32_t left_index,
                                             const RectifiedTimeSurface& right_surface,
                                             const ArcStarDetector& right_maps, std::int64_t t_us,
                                             const DisparityRange& range, const StereoMatchConfig& config,
                                             DenseRowScratch* scratch) {
  const SensorSize& rs = right_surface.rect_size();
  const int m = right_surface.margin();
  const int uc = left.uc, vc = left.vc;
  // Right centres uc - d must keep the descriptor window (margin m) inside the image.
  int d_lo = std::max(1, static_cast<int>(std::ceil(range.min_px)));
  int d_hi = static_cast<int>(std::floor(range.max_px));
  d_hi = std::min(d_hi, uc - m);
  d_lo = std::max(d_lo, uc - (rs.width_px - 1 - m));
  if (d_lo > d_hi) return std::nullopt;
  const int dv_max = static_cast<int>(std::floor(config.max_row_diff_px));
  const int v_lo = std::max(vc - dv_max, m);
  const int v_hi = std::min(vc + dv_max, rs.height_px - 1 - m);
  if (v_lo > v_hi) return std::nullopt;
  const SurfaceView sv = right_surface.windows(right_maps, t_us, uc - d_hi, v_lo, uc - d_lo, v_hi);
  const WindowScorer scorer(left.desc, sv);
  const int nd = d_hi - d_lo + 1;
  scratch->dots.resize(static_cast<std::size_t>(nd) * static_cast<std::size_t>(v_hi - v_lo + 1));
  // dots of row v: dots + (v - v_lo) * nd, [u - (uc - d_hi)]
  auto row_dots = [&](int v) { return scratch->dots.data() + static_cast<std::ptrdiff_t>(v - v_lo) * nd; };
  double best = -std::numeric_limits<double>::infinity();
  int best_u = 0, best_v = 0;
  const int step = std::max(1, config.search_stride);
  for (int v = v_lo; v <= v_hi; ++v) {
    float* dots = row_dots(v);
    scorer.dots(v, uc - d_hi, uc - d_lo, dots);
    // d ascending = u descending
    if (step == 1) scorer.offer_row(dots, uc - d_hi, uc - d_lo, v, /*descending=*/true, &best, &best_u, &best_v);
  }
  if (step > 1) {
    // Approximate: the disparities d_lo, d_lo + step, ... (every row, d ascending), then the
    // full-resolution neighbourhood +-(step - 1) of their best (every row) decides.
    int cbu = uc - d_lo, cbv = v_lo;
    // u = uc - d for d = d_lo + i step, i.e. the grid q = (d_hi - d_lo) % step + k step of the row.
    for (int v = v_lo; v <= v_hi; ++v) {
      scorer.offer_row_grid(row_dots(v), uc - d_hi, uc - d_lo, v, (d_hi - d_lo) % step, step, /*descending=*/true,
                            &best, &cbu, &cbv);
    }
    best = -std::numeric_limits<double>::infinity();
    const int cd = uc - cbu;
    const int fd_lo = std::max(d_lo, cd - (step - 1)), fd_hi = std::min(d_hi, cd + (step - 1));
    for (int v = v_lo; v <= v_hi; ++v) {
      scorer.offer_row(row_dots(v) + (d_hi - fd_hi), uc - fd_hi, uc - fd_lo, v, /*descending=*/true, &best, &best_u,
                       &best_v);
    }
  }
  if (!(best >= config.min_zncc)) return std::nullopt;
  const int best_d = uc - best_u;
  if (config.max_second_ratio < 1.0) {
    // Uniqueness: the best score more than 2 px away from the winner (every row), computed only here
    // (the scan above skips windows that cannot win): rejected if it reaches ratio * best.
    const double thr = config.max_second_ratio * best;
    if (thr > 0.0) {
      // Only whether some window reaches thr matters (the dot products of the scan, kept per row).
      for (int v = v_lo; v <= v_hi; ++v) {
        if (scorer.any_at_least(row_dots(v), uc - d_hi, uc - d_lo, v, thr, best_u - 2, best_u + 2)) {
          return std::nullopt;
        }
      }
    } else {
      double second = -std::numeric_limits<double>::infinity();
      for (int v = v_lo; v <= v_hi; ++v) {
        for (int d = d_lo; d <= d_hi; ++d) {
          if (std::abs(d - best_d) <= 2) continue;
          second = std::max(second, scorer.score(uc - d, v));
        }
      }
      if (second >= thr) return std::nullopt;
    }
  }
  const DenseRowSearch search{uc, vc, d_lo, d_hi, v_lo, v_hi, best_d, best_v};
  const double d_sub = dense_row_disparity(left.desc, search, best, sv, scorer, config);
  StereoFeature f;
  f.left = left.pos;
  f.right = Vec2(left.pos.x() - d_sub, left.pos.y() + (best_v - vc));
  f.desc_left = left.desc;
  f.left_index = left_index;
  f.score = best;
  f.raw_left = left.raw;
  if (!window_descriptor(sv.at(best_u - kPatchRadius, best_v - kPatchRadius), sv.stride, &f.desc_right,
                         &f.raw_right)) {
    return std::nullopt;
  }
  return f;
}

namespace {

// Inclusive bounds of window centres.
struct WindowBounds {
  int u_lo = 0, u_hi = -1, v_lo = 0, v_hi = -1;
  [[nodiscard]] bool empty() const noexcept { return u_lo > u_hi || v_lo > v_hi; }
};

// The square of half-side r around (cu, cv), clipped to the centres whose window fits the image.
WindowBounds clipped_square(int cu, int cv, int r, const SensorSize& rs, int m) noexcept {
  return {std::max(cu - r, m), std::min(cu + r, rs.width_px - 1 - m), std::max(cv - r, m),
          std::min(cv + r, rs.height_px - 1 - m)};
}

// The dense search of match_dense_window over the centres `S`, reading the surface through a view of
// the centres `V` (S within V; the sub-pixel step may read V beyond S). With `beyond` (a square that
// contains S): empty, before any sub-pixel step, also when the best lies on a side of S that `beyond`
// extends past.
std::optional<Vec2> search_window(const Descriptor& desc, int cu, int cv, const WindowBounds& S,
                                  const WindowBounds& V, const RectifiedTimeSurface& surface,
                                  const ArcStarDetector& maps, std::int64_t t_us, const DenseWindowOptions& o,
                                  DenseRowScratch* scratch, Descriptor* out_desc, const RawPatch* ssd_raw,
                                  RawPatch* out_raw, const WindowBounds* beyond = nullptr) {
  const int u_lo = S.u_lo, u_hi = S.u_hi, v_lo = S.v_lo, v_hi = S.v_hi;
  const double min_zncc = o.min_zncc;
  const int u0 = V.u_lo - kPatchRadius, v0 = V.v_lo - kPatchRadius;
  const int cols = (V.u_hi - V.u_lo) + kPatchSide, rows = (V.v_hi - V.v_lo) + kPatchSide;
  const SurfaceView sv = ssd_raw != nullptr ? surface.values(maps, t_us, u0, v0, u0 + cols - 1, v0 + rows - 1)
                                            : surface.windows(maps, t_us, V.u_lo, V.v_lo, V.u_hi, V.v_hi);
  const WindowScorer scorer(desc, sv);
  double best = -std::numeric_limits<double>::infinity();
  int bu = 0, bv = 0;
  // SSD score (ssd_raw): the first strict maximum over the centres (u, v) of the given rows and
  // columns, in row-major order, into (*b, *wu, *wv).
  auto scan_ssd = [&](int v_from, int v_to, int u_from, int u_to, int s, double* b, int* wu, int* wv) {
    for (int v = v_from; v <= v_to; v += s) {
      for (int u = u_from; u <= u_to; u += s) {
        const double score = window_neg_ssd(*ssd_raw, sv.at(u - kPatchRadius, v - kPatchRadius), sv.stride);
        if (score > *b) {
          *b = score;
          *wu = u;
          *wv = v;
        }
      }
    }
  };
  const int step = std::min(o.stride, std::max(o.radius_px, 1));
  if (step > 1) {
    // Approximate: the grid of step `step` through (cu, cv), then the full-resolution neighbourhood
    // +-(step - 1) of its best (or, if the clipped window holds no grid point, of the clamped centre).
    const int gu = grid_start(cu, u_lo, step), gv = grid_start(cv, v_lo, step);
    int cbu = std::clamp(cu, u_lo, u_hi), cbv = std::clamp(cv, v_lo, v_hi);
    scratch->dots.resize(static_cast<std::size_t>(u_hi - u_lo + 1));
    float* dots = scratch->dots.data();
    if (gu <= u_hi && gv <= v_hi) {
      const int gu_last = gu + step * ((u_hi - gu) / step);
      if (ssd_raw != nullptr) {
        scan_ssd(gv, v_hi, gu, u_hi, step, &best, &cbu, &cbv);
      } else {
        for (int v = gv; v <= v_hi; v += step) {
          scorer.dots(v, gu, gu_last, dots);
          scorer.offer_row_grid(dots, gu, gu_last, v, 0, step, /*descending=*/false, &best, &cbu, &cbv);
        }
      }
    }
    best = -std::numeric_limits<double>::infinity();
    const int nu_lo = std::max(u_lo, cbu - (step - 1)), nu_hi = std::min(u_hi, cbu + (step - 1));
    const int nv_lo = std::max(v_lo, cbv - (step - 1)), nv_hi = std::min(v_hi, cbv + (step - 1));
    if (ssd_raw != nullptr) {
      scan_ssd(nv_lo, nv_hi, nu_lo, nu_hi, 1, &best, &bu, &bv);
    } else {
      for (int v = nv_lo; v <= nv_hi; ++v) {
        scorer.dots(v, nu_lo, nu_hi, dots);
        scorer.offer_row(dots, nu_lo, nu_hi, v, /*descending=*/false, &best, &bu, &bv);
      }
    }
    if (ssd_raw != nullptr) {
      if (!(window_score(desc, sv.at(bu - kPatchRadius, bv - kPatchRadius), sv.stride) >= min_zncc)) {
        return std::nullopt;
      }
    } else if (!(best >= min_zncc)) {
      return std::nullopt;
    }
  } else if (ssd_raw != nullptr) {
    scan_ssd(v_lo, v_hi, u_lo, u_hi, 1, &best, &bu, &bv);
    if (!(window_score(desc, sv.at(bu - kPatchRadius, bv - kPatchRadius), sv.stride) >= min_zncc)) {
      return std::nullopt;
    }
  } else {
    scratch->dots.resize(static_cast<std::size_t>(u_hi - u_lo + 1));
    float* dots = scratch->dots.data();
    for (int v = v_lo; v <= v_hi; ++v) {
      scorer.dots(v, u_lo, u_hi, dots);
      scorer.offer_row(dots, u_lo, u_hi, v, /*descending=*/false, &best, &bu, &bv);
    }
    if (!(best >= min_zncc)) return std::nullopt;
  }
  auto at = [&](int u, int v) {
    return ssd_raw != nullptr ? window_neg_ssd(*ssd_raw, sv.at(u - kPatchRadius, v - kPatchRadius), sv.stride)
                              : scorer.score(u, v);
  };
  auto refine = [](double sm, double s0, double sp) {
    const double denom = sm - 2.0 * s0 + sp;
    return denom < 0.0 ? std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5) : 0.0;
  };
  if (beyond != nullptr && !((bu > u_lo || u_lo == beyond->u_lo) && (bu < u_hi || u_hi == beyond->u_hi) &&
                             (bv > v_lo || v_lo == beyond->v_lo) && (bv < v_hi || v_hi == beyond->v_hi))) {
    return std::nullopt;
  }
  Vec2 pos(bu, bv);
  Vec2 shift;
  const int bq0 = bu - kPatchRadius - u0, br0 = bv - kPatchRadius - v0;
  if (o.subpixel && o.method == SubpixelMethod::Lk &&
      (ssd_raw != nullptr
           ? refine_lk_raw_strided(*ssd_raw, sv.at(u0, v0), sv.stride, cols, rows, bq0, br0, &shift,
                                   o.lk_max_iterations, o.lk_min_step_px)
           : refine_lk_strided(desc, sv.at(u0, v0), sv.stride, cols, rows, bq0, br0, /*two_d=*/true, &shift,
                               o.lk_max_iterations, o.lk_min_step_px))) {
    pos += shift;
  } else if (o.subpixel) {
    if (bu > u_lo && bu < u_hi) pos.x() += refine(at(bu - 1, bv), best, at(bu + 1, bv));
    if (bv > v_lo && bv < v_hi) pos.y() += refine(at(bu, bv - 1), best, at(bu, bv + 1));
  }
  // The descriptor at the rounded refined position (the centre a caller derives from it).
  const int du = std::clamp(static_cast<int>(std::lround(pos.x())), V.u_lo, V.u_hi);
  const int dv = std::clamp(static_cast<int>(std::lround(pos.y())), V.v_lo, V.v_hi);
  if (out_desc != nullptr &&
      !window_descriptor(sv.at(du - kPatchRadius, dv - kPatchRadius), sv.stride, out_desc, out_raw)) {
    return std::nullopt;
  }
  return pos;
}

}  // namespace

std::optional<Vec2> match_dense_window(const Descriptor& desc, const Vec2& center, const RectifiedTimeSurface& surface,
                                       const ArcStarDetector& maps, std::int64_t t_us, const DenseWindowOptions& o,
                                       DenseRowScratch* scratch, Descriptor* out_desc, const RawPatch* ssd_raw,
                                       RawPatch* out_raw) {
  if (!center.allFinite()) return std::nullopt;
  const SensorSize& rs = surface.rect_size();
  const int m = surface.margin();
  const double cu_d = std::round(center.x()), cv_d = std::round(center.y());
  if (cu_d < -1e6 || cu_d > 1e6 || cv_d < -1e6 || cv_d > 1e6) return std::nullopt;
  const int cu = static_cast<int>(cu_d), cv = static_cast<int>(cv_d);
  const WindowBounds full = clipped_square(cu, cv, o.radius_px, rs, m);
  if (full.empty()) return std::nullopt;
  if (o.near_radius_px > 0 && o.near_radius_px < o.radius_px) {
    // Near the prediction first. Its best stands unless it lies on a side of the near square that the
    // full square extends beyond (the peak may lie outside) or nothing reached min_zncc: then the
    // full square decides. The view reaches 2 px beyond the near square (within the full one), so
    // that LK has the samples it would read in the full one.
    const WindowBounds near = clipped_square(cu, cv, o.near_radius_px, rs, m);
    if (!near.empty()) {
      const WindowBounds view = clipped_square(cu, cv, std::min(o.near_radius_px + 2, o.radius_px), rs, m);
      std::optional<Vec2> pos =
          search_window(desc, cu, cv, near, view, surface, maps, t_us, o, scratch, out_desc, ssd_raw, out_raw, &full);
      if (pos) return pos;
    }
  }
  return search_window(desc, cu, cv, full, full, surface, maps, t_us, o, scratch, out_desc, ssd_raw, out_raw);
}

std::optional<StereoFeature> match_corner_row(const FeaturePoint& left, std::uint32_t left_index,
                                              const std::vector<FeaturePoint>& right, const DisparityRange& range,
                                              const StereoMatchConfig& config) {
  double best = -std::numeric_limits<double>::infinity();
  const FeaturePoint* best_r = nullptr;
  for (const FeaturePoint& r : right) {
    if (std::abs(r.pos.y() - left.pos.y()) > config.max_row_diff_px) continue;
    const double d = left.pos.x() - r.pos.x();
    if (d < range.min_px || d > range.max_px || d <= 0.0) continue;
    const double s = descriptor_score(left.desc, r.desc);
    if (s > best) {
      best = s;
      best_r = &r;
    }
  }
  if (best_r == nullptr || !(best >= config.min_zncc)) return std::nullopt;
  StereoFeature f;
  f.left = left.pos;
  f.right = best_r->pos;
  f.desc_left = left.desc;
  f.desc_right = best_r->desc;
  f.raw_left = left.raw;
  f.raw_right = best_r->raw;
  f.left_index = left_index;
  f.score = best;
  return f;
}

// --- temporal + circular -------------------------------------------------------------------------

namespace {

// Uniform grid over a point set (cell side = the search radius): the points within the radius of a
// query lie in the 3x3 cells around it. Points of a cell are kept in increasing index order.
class PointGrid {
 public:
  template <class GetPos>
  PointGrid(std::size_t n, double cell_px, GetPos&& pos) : cell_(std::max(cell_px, 1e-3)) {
    double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
    bool first = true;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 p = pos(i);
      if (!p.allFinite()) continue;
      if (first) {
        min_x = max_x = p.x();
        min_y = max_y = p.y();
        first = false;
      }
      min_x = std::min(min_x, p.x());
      min_y = std::min(min_y, p.y());
      max_x = std::max(max_x, p.x());
      max_y = std::max(max_y, p.y());
    }
    ox_ = min_x;
    oy_ = min_y;
    nx_ = static_cast<int>(std::min(4096.0, std::floor((max_x - min_x) / cell_))) + 1;
    ny_ = static_cast<int>(std::min(4096.0, std::floor((max_y - min_y) / cell_))) + 1;
    std::vector<int> cell_of(n, -1);
    start_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 p = pos(i);
      if (!p.allFinite()) continue;
      const int cx = std::min(nx_ - 1, static_cast<int>(std::floor((p.x() - ox_) / cell_)));
      const int cy = std::min(ny_ - 1, static_cast<int>(std::floor((p.y() - oy_) / cell_)));
      cell_of[i] = cy * nx_ + cx;
      ++start_[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(static_cast<std::size_t>(start_.back()));
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (cell_of[i] < 0) continue;
      items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<std::int32_t>(i);
    }
  }
  // Calls f(index) for every point in the 3x3 cells around q (a superset of those within the radius).
  template <class F>
  void near(const Vec2& q, F&& f) const {
    if (!q.allFinite() || items_.empty()) return;
    const double fx = std::floor((q.x() - ox_) / cell_);
    const double fy = std::floor((q.y() - oy_) / cell_);
    if (fx < -1.0 || fy < -1.0 || fx > nx_ || fy > ny_) return;
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
        const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
        for (int k = start_[c]; k < start_[c + 1]; ++k) f(items_[static_cast<std::size_t>(k)]);
      }
    }
  }

 private:
  double cell_;
  double ox_ = 0.0, oy_ = 0.0;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_;
  std::vector<std::int32_t> items_;
};

}  // namespace

std::vector<PredictedFeature> predict_features(const std::vector<StereoFeature>& prev,
                                               const RectifiedStereoCamera& cam, const SE3* T_cur_prev) {
  std::vector<PredictedFeature> out(prev.size());
  for (std::size_t j = 0; j < prev.size(); ++j) {
    const StereoFeature& p = prev[j];
    PredictedFeature& o = out[j];
    if (T_cur_prev == nullptr) {
      o = {p.left, p.right, true};
      continue;
    }
    const double d = p.disparity_px();
    if (!(d > 0.0)) continue;
    const Vec3 X = cam.triangulate(p.left, d);
    const Vec3 Xc = *T_cur_prev * X;
    if (!(Xc.z() > 1e-6)) continue;
    o.left = p.left + (cam.project_left(Xc) - cam.project_left(X));
    o.right = p.right + (cam.project_right(Xc) - cam.project_right(X));
    o.valid = o.left.allFinite() && o.right.allFinite();
  }
  return out;
}

CircularResult circular_match(const std::vector<StereoFeature>& prev, const std::vector<PredictedFeature>& predicted,
                              const std::vector<FeaturePoint>& cur_left, const std::vector<StereoFeature>& cur,
                              const TemporalMatchConfig& temporal, const CircularMatchConfig& circular) {
  ESVO_CHECK(predicted.size() == prev.size()) << predicted.size() << " vs " << prev.size();
  CircularResult result;
  const double r2 = temporal.search_radius_px * temporal.search_radius_px;
  // L(t-dt) -> L(t): the best current left feature for every previous feature (ties: lower index).
  const PointGrid left_grid(cur_left.size(), temporal.search_radius_px, [&](std::size_t a) { return cur_left[a].pos; });
  std::vector<std::int32_t> forward(prev.size(), -1);
  for (std::size_t j = 0; j < prev.size(); ++j) {
    if (!predicted[j].valid) continue;
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t ab = -1;
    left_grid.near(predicted[j].left, [&](std::int32_t a) {
      const FeaturePoint& f = cur_left[static_cast<std::size_t>(a)];
      if ((f.pos - predicted[j].left).squaredNorm() > r2) return;
      const double s = descriptor_score(prev[j].desc_left, f.desc);
      if (s > best || (s == best && a < ab)) {
        best = s;
        ab = a;
      }
    });
    if (ab >= 0 && best >= temporal.min_zncc) {
      forward[j] = ab;
      ++result.temporal_matches;
    }
  }
  // R(t) -> R(t-dt), then close the loop.
  struct Loop {
    std::int32_t cur = -1;
    double error = std::numeric_limits<double>::infinity();
  };
  std::vector<Loop> best_loop(prev.size());
  const double max_err2 = circular.max_loop_error_px * circular.max_loop_error_px;
  const PointGrid right_grid(prev.size(), temporal.search_radius_px, [&](std::size_t j) {
    return predicted[j].valid ? predicted[j].right : Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0);
  });
  for (std::size_t c = 0; c < cur.size(); ++c) {
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t jb = -1;
    right_grid.near(cur[c].right, [&](std::int32_t j) {
      const auto ju = static_cast<std::size_t>(j);
      if ((cur[c].right - predicted[ju].right).squaredNorm() > r2) return;
      const double s = descriptor_score(cur[c].desc_right, prev[ju].desc_right);
      if (s > best || (s == best && j < jb)) {
        best = s;
        jb = j;
      }
    });
    if (jb < 0 || !(best >= temporal.min_zncc)) continue;
    const std::int32_t a = forward[static_cast<std::size_t>(jb)];
    if (a < 0) continue;
    const double err2 = (cur_left[static_cast<std::size_t>(a)].pos - cur[c].left).squaredNorm();
    if (err2 > max_err2) continue;
    Loop& l = best_loop[static_cast<std::size_t>(jb)];
    if (err2 < l.error) l = {static_cast<std::int32_t>(c), err2};
  }
  std::vector<std::pair<std::int32_t, std::int32_t>> kept;  // (cur, prev)
  for (std::size_t j = 0; j < prev.size(); ++j) {
    if (best_loop[j].cur >= 0) kept.emplace_back(best_loop[j].cur, static_cast<std::int32_t>(j));
  }
  std::sort(kept.begin(), kept.end());
  result.quads.reserve(kept.size());
  for (const auto& [c, j] : kept) {
    const StereoFeature& sc = cur[static_cast<std::size_t>(c)];
    const StereoFeature& sp = prev[static_cast<std::size_t>(j)];
    QuadMatch q;
    q.prev_left = sp.left;
    q.prev_right = sp.right;
    q.cur_left = sc.left;
    q.cur_right = sc.right;
    q.id = sc.left_index;
    result.quads.push_back(q);
  }
  return result;
}

}  // namespace esvo::frontend
