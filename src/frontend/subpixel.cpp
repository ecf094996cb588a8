#include "esvo/frontend/subpixel.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>

#include "lk.hpp"
#include "subpixel_strided.hpp"

namespace esvo::frontend {

double parabola_offset(double sm, double s0, double sp) noexcept {
  const double denom = sm - 2.0 * s0 + sp;
  return denom < 0.0 ? std::clamp(0.5 * (sm - sp) / denom, -0.5, 0.5) : 0.0;
}

bool refine_lk_strided_scalar(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows,
                              int q0, int r0, bool two_d, Vec2* shift, int max_iterations,
                              double min_step_px) noexcept {
  if (q0 - 2 < 0 || q0 + kPatchSide + 2 > cols) return false;
  if (two_d && (r0 - 2 < 0 || r0 + kPatchSide + 2 > rows)) return false;
  if (!two_d && (r0 < 0 || r0 + kPatchSide > rows)) return false;
  // The descriptor and a mask of the real samples, padded.
  double d[kLkLanes] = {};
  double mask[kLkLanes] = {};
  for (int k = 0; k < kPatchSize; ++k) {
    d[k] = static_cast<double>(desc[static_cast<std::size_t>(k)]);
    mask[k] = 1.0;
  }
  const double sum_d = lk_lane_sum(d);
  double px = 0.0, py = 0.0;
  for (int it = 0; it < max_iterations; ++it) {
    const int ix = static_cast<int>(std::floor(px)), iy = static_cast<int>(std::floor(py));
    const double fx = px - ix, fy = py - iy;
    const bool lower = two_d || fy > 0.0;  // else the rows below are not read (v01 = v00, v11 = v10)
    // With c = I - mean over the samples, the gain a and offset b of the photometric model in closed
    // form, and J = (a gx, a gy (0 in 1D), c, 1):
    //   H = [a^2 Sxx, a^2 Sxy, a Sxc, a Sx; ., a^2 Syy, a Syc, a Sy; ., ., Scc, Sc; ., ., ., 25],
    //   g = J res with res = a c - d: (a (a Sxc - Sxd), a (a Syc - Syd), a Scc - Scd, a Sc - Sd).
    LkSums s;
    lk_sample_sums(block + (r0 + iy) * stride + q0 + ix, stride, fx, fy, lower, d, mask, &s);
    const double sii = s.cc, sid = s.cd;
    if (sii <= 1e-12 || sid <= 0.0) return false;
    const double a = sid / sii, aa = a * a;
    const double sxc = s.xc, sc = s.c;
    std::array<double, 10> H{aa * s.xx, 0.0, a * sxc, a * s.x, 1.0, 0.0, 0.0, sii, sc, static_cast<double>(kPatchSize)};
    std::array<double, 4> g{a * (a * sxc - s.xd), 0.0, a * sii - sid, a * sc - sum_d};
    if (two_d) {
      const double syc = s.yc;
      H[1] = aa * s.xy;
      H[4] = aa * s.yy;
      H[5] = a * syc;
      H[6] = a * s.y;
      g[1] = a * (a * syc - s.yd);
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
                           int r0, Vec2* shift, int max_iterations, double min_step_px) noexcept {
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

bool refine_lk(const Descriptor& desc, const float* block, int cols, int rows, int q0, int r0, bool two_d,
               Vec2* shift) noexcept {
  return refine_lk_strided(desc, block, cols, cols, rows, q0, r0, two_d, shift);
}

bool refine_lk_raw(const RawPatch& raw, const float* block, int cols, int rows, int q0, int r0, Vec2* shift) noexcept {
  return refine_lk_raw_strided(raw, block, cols, cols, rows, q0, r0, shift);
}

}  // namespace esvo::frontend
