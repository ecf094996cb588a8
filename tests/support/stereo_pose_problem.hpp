#pragma once
// Synthetic frame-to-frame stereo pose problems for the estimation tests and benchmarks: random 3D
// points in front of a rectified rig, a known motion T_cur_prev, Gaussian pixel noise on all four
// observations of each quad, and a share of outlier quads whose current observations are wrong
// (a consistent stereo pair somewhere else in the image, at least `outlier_min_offset_px` away).

#include <algorithm>
#include <cstdint>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo::test {

struct PoseProblemOptions {
  double f_px = 226.0;
  int width_px = 346;
  int height_px = 260;
  double baseline_m = 0.1;
  double min_depth_m = 1.0;
  double max_depth_m = 5.0;
  int num_quads = 100;
  double outlier_ratio = 0.0;
  double noise_px = 0.3;
  double outlier_min_offset_px = 8.0;
  SE3 T_cur_prev;
  std::uint64_t seed = 1;
};

// MVSEC-like (DAVIS 346, f b ≈ 23 px·m) and DSEC-like (640×480, f b ≈ 340 px·m) rigs and motions.
inline PoseProblemOptions mvsec_like(int num_quads, double outlier_ratio) {
  PoseProblemOptions o;
  o.num_quads = num_quads;
  o.outlier_ratio = outlier_ratio;
  o.T_cur_prev = SE3::exp((Vec6() << 0.04, -0.01, 0.03, 0.01, -0.02, 0.015).finished());
  return o;
}
inline PoseProblemOptions dsec_like(int num_quads, double outlier_ratio) {
  PoseProblemOptions o;
  o.f_px = 568.0;
  o.width_px = 640;
  o.height_px = 480;
  o.baseline_m = 0.6;
  o.min_depth_m = 4.0;
  o.max_depth_m = 40.0;
  o.num_quads = num_quads;
  o.outlier_ratio = outlier_ratio;
  o.T_cur_prev = SE3::exp((Vec6() << 0.02, 0.01, -0.5, -0.004, 0.012, 0.003).finished());
  return o;
}

struct PoseProblem {
  RectifiedStereoCamera camera;
  SE3 T_cur_prev;
  std::vector<QuadMatch> quads;
  std::vector<bool> is_outlier;
  std::uint32_t num_outliers = 0;
};

inline PoseProblem make_pose_problem(const PoseProblemOptions& o) {
  PoseProblem p;
  p.camera = {o.f_px, 0.5 * (o.width_px - 1), 0.5 * (o.height_px - 1), o.baseline_m};
  p.T_cur_prev = o.T_cur_prev;
  Rng rng(o.seed);
  const auto inside = [&](const Vec2& px) {
    return px.x() >= 0.0 && px.y() >= 0.0 && px.x() <= o.width_px - 1.0 && px.y() <= o.height_px - 1.0;
  };
  const auto noise = [&]() { return Vec2(o.noise_px * rng.normal(), o.noise_px * rng.normal()); };
  p.quads.reserve(static_cast<std::size_t>(o.num_quads));
  while (static_cast<int>(p.quads.size()) < o.num_quads) {
    const Vec2 px(rng.uniform(0.0, o.width_px - 1.0), rng.uniform(0.0, o.height_px - 1.0));
    // Uniform in inverse depth, as features of a real scene are.
    const double inv_z = rng.uniform(1.0 / o.max_depth_m, 1.0 / o.min_depth_m);
    const double z = 1.0 / inv_z;
    const Vec3 X((px.x() - p.camera.cx) * z / o.f_px, (px.y() - p.camera.cy) * z / o.f_px, z);
    const Vec3 Xc = o.T_cur_prev * X;
    if (Xc.z() < 0.1) continue;
    const Vec2 pl = p.camera.project_left(X), pr = p.camera.project_right(X);
    const Vec2 cl = p.camera.project_left(Xc), cr = p.camera.project_right(Xc);
    if (!inside(pr) || !inside(cl) || !inside(cr)) continue;
    QuadMatch q;
    q.prev_left = pl + noise();
    q.prev_right = pr + noise();
    q.cur_left = cl + noise();
    q.cur_right = cr + noise();
    q.id = static_cast<std::uint32_t>(p.quads.size());
    p.quads.push_back(q);
  }
  // Outliers: a random subset gets current observations of some other place.
  const auto n = static_cast<std::uint32_t>(p.quads.size());
  p.is_outlier.assign(n, false);
  std::vector<std::uint32_t> order(n);
  for (std::uint32_t i = 0; i < n; ++i) order[i] = i;
  for (std::uint32_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.uniform_index(i)]);  // Fisher-Yates
  p.num_outliers = static_cast<std::uint32_t>(o.outlier_ratio * n + 0.5);
  for (std::uint32_t k = 0; k < p.num_outliers; ++k) {
    QuadMatch& q = p.quads[order[k]];
    for (;;) {
      const Vec2 cl(rng.uniform(0.0, o.width_px - 1.0), rng.uniform(0.0, o.height_px - 1.0));
      const double d = rng.uniform(0.5, 0.25 * o.width_px);
      const Vec2 cr(cl.x() - d, cl.y());
      if (!inside(cr)) continue;
      if ((cl - q.cur_left).norm() < o.outlier_min_offset_px || (cr - q.cur_right).norm() < o.outlier_min_offset_px)
        continue;
      q.cur_left = cl;
      q.cur_right = cr;
      break;
    }
    p.is_outlier[order[k]] = true;
  }
  return p;
}

}  // namespace esvo::test
