#pragma once
// ZNCC of a descriptor with the time-surface windows of a search, fast and exact: the window means and
// sums of squares come from the surface memo (SurfaceView); per window only the float dot product with
// the descriptor remains (it has zero mean, so dot(d, w - mean) = dot(d, w) - mean * sum(d)). And the
// pruned argmax over rows of windows that the dense searches share (WindowScorer::offer_row).

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>

#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend {

// out[k] = the dot product of the descriptor `d` with the window whose top-left value is tl + k, k in
// [0, n) (one row of candidates), each summed in float in the order r, q. The plain C++ twin of the
// kernels of kernels/window_dots.cpp; window_dots() runs the one of active_isa() (same bits).
inline void window_dots_scalar(const float* d, const float* tl, std::ptrdiff_t stride, int n, float* out) noexcept {
  for (int k = 0; k < n; ++k) {
    float dot = 0.0F;
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * stride + k;
      for (int q = 0; q < kPatchSide; ++q) dot += d[r * kPatchSide + q] * row[q];
    }
    out[k] = dot;
  }
}

void window_dots(const float* d, const float* tl, std::ptrdiff_t stride, int n, float* out) noexcept;

// The candidate test of WindowScorer::candidate_mask for windows [0, n) of a row: with
// num = dots[k] - mean[k] * dsum, window k is a candidate iff (ss[k] > kFlatWindowSs) & (num > 0) &
// (num^2 > bb * ss[k]); bit k % 4 of group[k / 4] is then set (`group` zeroed by the caller). Returns
// whether any is. The plain C++ twin of kernels/row_candidates.cpp; row_candidates() runs the kernel
// of active_isa() (same bits).
inline bool row_candidates_scalar(const float* dots, const double* mean, const double* ss, double bb, double dsum,
                                  int n, std::uint8_t* group) noexcept {
  bool any = false;
  for (int k = 0; k < n; ++k) {
    const double num = static_cast<double>(dots[k]) - mean[k] * dsum;
    const bool c = (ss[k] > kFlatWindowSs) & (num > 0.0) & (num * num > bb * ss[k]);
    group[static_cast<std::size_t>(k / 4)] |= static_cast<std::uint8_t>(c ? 1 << (k % 4) : 0);
    any = any || c;
  }
  return any;
}
bool row_candidates(const float* dots, const double* mean, const double* ss, double bb, double dsum, int n,
                    std::uint8_t* group) noexcept;

// ZNCC of a normalised descriptor with the 5x5 window whose top-left value is `tl` (row stride `stride`).
[[nodiscard]] inline double window_score(const Descriptor& d, const float* tl, std::ptrdiff_t stride) noexcept {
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
  if (ss <= kFlatWindowSs) return 0.0;
  return std::clamp(dot / std::sqrt(ss), -1.0, 1.0);
}

// The normalised descriptor (and, optionally, the raw patch) of the 5x5 window at `tl`; false if flat.
inline bool window_descriptor(const float* tl, std::ptrdiff_t stride, Descriptor* out,
                              RawPatch* raw = nullptr) noexcept {
  float w[kPatchSize];
  for (int r = 0; r < kPatchSide; ++r) {
    for (int q = 0; q < kPatchSide; ++q) w[r * kPatchSide + q] = tl[r * stride + q];
  }
  if (raw != nullptr) std::copy(w, w + kPatchSize, raw->begin());
  return normalize_patch(w, kPatchSize, out->data());
}

// Minus the sum of squared differences between `raw` and the 5x5 window at `tl` (greater = better).
[[nodiscard]] inline double window_neg_ssd(const RawPatch& raw, const float* tl, std::ptrdiff_t stride) noexcept {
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

// The ZNCC of a descriptor with the windows of a memoised surface view, and the running argmax.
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
    window_dots(d_.data(), sv_.at(u_lo - kPatchRadius, v - kPatchRadius), sv_.stride, u_hi - u_lo + 1, out);
  }
  // The ZNCC of the window centred at (u, v) given its dot product.
  [[nodiscard]] double score(float dot, int u, int v) const noexcept {
    const std::ptrdiff_t i = sv_.index(u, v);
    const double ss = sv_.ss[i];
    if (ss <= kFlatWindowSs) return 0.0;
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
    if (ss > kFlatWindowSs) {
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
  // as in offer(); row_candidates). `group` must be zeroed; returns whether any bit is set.
  bool candidate_mask(const float* dots, int u_lo, int v, int n, double b, std::uint8_t* group) const noexcept {
    const double* mean = sv_.mean + sv_.index(u_lo, v);
    const double* ss = sv_.ss + sv_.index(u_lo, v);
    const double bb = b * b * (1.0 - 1e-12);
    return row_candidates(dots, mean, ss, bb, dsum_, n, group);
  }
  // offer() for the centres (u, v), u in [u_lo, u_hi], dots[u - u_lo], in increasing u (or decreasing
  // with `descending`). A window that cannot beat the best at the start of the row cannot beat the
  // running best either, so a row without a window that passes the (branch-free) test against that
  // best is skipped, the others are offered in order: same result as offering every window.
  void offer_row(const float* dots, int u_lo, int u_hi, int v, bool descending, double* best, int* bu, int* bv) const {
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
  void offer_row_grid(const float* dots, int u_lo, int u_hi, int v, int first, int step, bool descending, double* best,
                      int* bu, int* bv) const {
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

}  // namespace esvo::frontend
