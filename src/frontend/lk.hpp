#pragma once
// The Lucas-Kanade refinement of refine_lk (subpixel.hpp) on a strided block: refine_lk_strided runs
// the kernel of active_isa() (kernels/lk.cpp, lk.inc), refine_lk_strided_scalar (subpixel.cpp) is its
// plain C++ twin. Each sum over the 25 samples is accumulated in 4 interleaved partial sums (sample k
// into partial k % 4, the samples padded with zeros to kLkLanes) and then added as (p0 + p1) + (p2 +
// p3): a fixed order that vectors of 4 doubles follow lane by lane.

#include <array>
#include <cmath>
#include <cstddef>

#include "esvo/common/types.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend {

inline constexpr int kLkLanes = 28;
inline constexpr int kLkGroups = kLkLanes / 4;

// With c = (I - mean_i) * mask: sums of c^2, c d, c, gx^2, gx gy, gy^2, gx c, gy c, gx, gy, gx d, gy d.
struct LkSums {
  double mean_i = 0.0;
  double cc = 0.0, cd = 0.0, c = 0.0, xx = 0.0, xy = 0.0, yy = 0.0, xc = 0.0, yc = 0.0, x = 0.0, y = 0.0, xd = 0.0,
         yd = 0.0;
};

// The sum of v[0, kLkLanes) in the order above.
[[gnu::always_inline]] inline double lk_lane_sum(const double* v) noexcept {
  double p[4] = {};
  for (int g = 0; g < kLkGroups; ++g) {
    for (int j = 0; j < 4; ++j) p[j] += v[4 * g + j];
  }
  return (p[0] + p[1]) + (p[2] + p[3]);
}

// One step's samples, gradients and sums (of refine_lk_strided_scalar). `tl`: the top-left sample of the
// 5x5 grid at the integer part of the shift, rows `stride` apart;
// (fx, fy) its fractional part; `lower`: whether the row below each sample row is read (else it is
// taken equal to it, fy = 0 in 1D). d, mask: the descriptor and 1 for the 25 real samples, padded with 0.
[[gnu::always_inline]] inline void lk_sample_sums(const float* tl, std::ptrdiff_t stride, double fx, double fy,
                                                  bool lower, const double* d, const double* mask,
                                                  LkSums* out) noexcept {
  const double ofx = 1 - fx, ofy = 1 - fy;
  double I[kLkLanes] = {}, gx[kLkLanes] = {}, gy[kLkLanes] = {};
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row0 = tl + r * stride;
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
  const double mean_i = lk_lane_sum(I) / kPatchSize;
  double cc[4] = {}, cd[4] = {}, cs[4] = {}, xx[4] = {}, xy[4] = {}, yy[4] = {}, xc[4] = {}, yc[4] = {}, xs[4] = {},
         ys[4] = {}, xd[4] = {}, yd[4] = {};
  for (int g = 0; g < kLkGroups; ++g) {
    for (int j = 0; j < 4; ++j) {
      const int k = 4 * g + j;
      const double c = (I[k] - mean_i) * mask[k];
      cc[j] += c * c;
      cd[j] += c * d[k];
      cs[j] += c;
      xx[j] += gx[k] * gx[k];
      xc[j] += gx[k] * c;
      xs[j] += gx[k];
      xd[j] += gx[k] * d[k];
      xy[j] += gx[k] * gy[k];
      yy[j] += gy[k] * gy[k];
      yc[j] += gy[k] * c;
      ys[j] += gy[k];
      yd[j] += gy[k] * d[k];
    }
  }
  auto sum = [](const double* p) { return (p[0] + p[1]) + (p[2] + p[3]); };
  out->mean_i = mean_i;
  out->cc = sum(cc);
  out->cd = sum(cd);
  out->c = sum(cs);
  out->xx = sum(xx);
  out->xy = sum(xy);
  out->yy = sum(yy);
  out->xc = sum(xc);
  out->yc = sum(yc);
  out->x = sum(xs);
  out->y = sum(ys);
  out->xd = sum(xd);
  out->yd = sum(yd);
}

// x with H x = b for the symmetric positive semi-definite 4x4 H given by its upper triangle (row
// major: 00 01 02 03 11 12 13 22 23 33): an LDL^T factorisation without pivoting, unrolled. A pivot
// that is not above 1e-12 times its diagonal entry (a direction the data do not constrain) gets a
// zero step, as a pseudo-inverse would.
inline void solve_normal4(const std::array<double, 10>& h, const std::array<double, 4>& b,
                          std::array<double, 4>* x) noexcept {
  const double a[4][4] = {
      {h[0], h[1], h[2], h[3]}, {h[1], h[4], h[5], h[6]}, {h[2], h[5], h[7], h[8]}, {h[3], h[6], h[8], h[9]}};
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

bool refine_lk_strided(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0,
                       int r0, bool two_d, Vec2* shift, int max_iterations = kLkMaxIterations,
                       double min_step_px = kLkMinStepPx) noexcept;
bool refine_lk_strided_scalar(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows,
                              int q0, int r0, bool two_d, Vec2* shift, int max_iterations = kLkMaxIterations,
                              double min_step_px = kLkMinStepPx) noexcept;

}  // namespace esvo::frontend
