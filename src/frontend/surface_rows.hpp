#pragma once
// The row loops of the time-surface memo (RectifiedTimeSurface::ensure_values / ensure_windows) as
// plain C++ (the *_scalar twins, always inlined), and box3_rows / window_stats, which run them compiled
// for active_isa() (kernels/surface_rows.cpp: the compiler vectorises them without reordering any
// operation, so every level gives the same bits).

#include <cstddef>

#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend::detail {

// The row stride of window_stats' row sums (RectifiedTimeSurface's tile width).
inline constexpr int kRowSumStride = 1024;

// value[v w + q] = the 3x3 sum of tau around (q, v) (row by row, left to right) times 1/9, for v in
// [v_beg, v_end), q in [u_beg, u_end) (the 3x3 within the image; w = the row stride of both).
[[gnu::always_inline]] inline void box3_rows_scalar(const float* tau, int w, int u_beg, int u_end, int v_beg, int v_end,
                                                    float* value) noexcept {
  for (int v = v_beg; v < v_end; ++v) {
    const float* a = tau + static_cast<std::ptrdiff_t>(v - 1) * w - 1;
    const float* b = a + w;
    const float* c = b + w;
    float* o = value + static_cast<std::ptrdiff_t>(v) * w;
    for (int q = u_beg; q < u_end; ++q) {
      const float sum = a[q] + a[q + 1] + a[q + 2] + b[q] + b[q + 1] + b[q + 2] + c[q] + c[q + 1] + c[q + 2];
      o[q] = sum * (1.0F / 9.0F);
    }
  }
}

// For the centres (u, v), u in [u_beg, u_end), v in [v_beg, v_end) (their 5x5 windows within the image):
// mean[v w + u] and ss[v w + u], the mean and the sum of squared deviations sum(x^2) - sum(x) * mean of
// the window of `value`, through the row sums over 5 values of the rows v_beg - 2 .. v_end + 1, kept in
// hsum / hsq (row stride kRowSumStride >= u_end - u_beg, (v_end - v_beg + 4) rows).
[[gnu::always_inline]] inline void window_stats_scalar(const float* value, int w, int u_beg, int u_end, int v_beg,
                                                       int v_end, double* hsum, double* hsq, double* mean,
                                                       double* ss) noexcept {
  const int n = u_end - u_beg;
  for (int y = v_beg - kPatchRadius; y < v_end + kPatchRadius; ++y) {
    const float* row = value + static_cast<std::ptrdiff_t>(y) * w + (u_beg - kPatchRadius);
    double* hs = hsum + static_cast<std::ptrdiff_t>(y - (v_beg - kPatchRadius)) * kRowSumStride;
    double* hq = hsq + static_cast<std::ptrdiff_t>(y - (v_beg - kPatchRadius)) * kRowSumStride;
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
    double* m_row = mean + static_cast<std::ptrdiff_t>(v) * w + u_beg;
    double* ss_row = ss + static_cast<std::ptrdiff_t>(v) * w + u_beg;
    for (int q = 0; q < n; ++q) {
      double a = 0.0, b = 0.0;
      for (int k = 0; k < kPatchSide; ++k) {
        a += hsum[static_cast<std::size_t>((r + k) * kRowSumStride + q)];
        b += hsq[static_cast<std::size_t>((r + k) * kRowSumStride + q)];
      }
      const double m = a / kPatchSize;
      m_row[q] = m;
      ss_row[q] = b - a * m;
    }
  }
}

void box3_rows(const float* tau, int w, int u_beg, int u_end, int v_beg, int v_end, float* value) noexcept;
void window_stats(const float* value, int w, int u_beg, int u_end, int v_beg, int v_end, double* hsum, double* hsq,
                  double* mean, double* ss) noexcept;

}  // namespace esvo::frontend::detail
