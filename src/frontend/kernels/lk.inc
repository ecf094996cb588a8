// The LK kernel of refine_lk_strided (kernels/lk.cpp includes it once per level, under
// `#pragma GCC target`): refine_lk_strided_scalar (subpixel.cpp) with its sums over the samples in
// vectors of 4 doubles, partial sum j of the twin in lane j. Expects lk.hpp, inside a namespace.

using DoubleX4 = double __attribute__((vector_size(32)));

[[gnu::always_inline]] inline double lane_sum(DoubleX4 v) noexcept { return (v[0] + v[1]) + (v[2] + v[3]); }

bool refine_impl(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0, int r0,
                 bool two_d, Vec2* shift, int max_iterations, double min_step_px) noexcept {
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
  for (int v = 0; v < kLkGroups; ++v) {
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
    for (int v = 0; v < kLkGroups; ++v) {
      DoubleX4 x;
      std::memcpy(&x, I + 4 * v, sizeof x);
      s_i += x;
    }
    const double mean_i = lane_sum(s_i) / kPatchSize;
    DoubleX4 s_cc{}, s_cd{}, s_c{}, s_xx{}, s_xy{}, s_yy{}, s_xc{}, s_yc{}, s_x{}, s_y{}, s_xd{}, s_yd{};
    for (int v = 0; v < kLkGroups; ++v) {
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
    std::array<double, 10> H{
        aa * lane_sum(s_xx), 0.0, a * sxc, a * lane_sum(s_x), 1.0, 0.0, 0.0, sii, sc, static_cast<double>(kPatchSize)};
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
