// The lane kernel(s) of pose_lanes.cpp, included there twice: under `#pragma GCC target`
// "arch=x86-64-v4" (namespace v4) and "arch=x86-64-v3" (namespace v3) (isa_builds.inc). A target
// attribute on a wrapper would not do: GCC lowers generic vector comparisons to scalar code before
// inlining.

constexpr int kLanes = 8;
using D8 = double __attribute__((vector_size(64)));
using M8 = long long __attribute__((vector_size(64)));  // -1 (true) / 0 per lane
static_assert(sizeof(D8) == kLanes * sizeof(double));

// The lanes of one group of 8 points from index `base` (the padding lanes repeat the last point).
struct Group {
  D8 X[3];
  D8 obs[4];
  int live = 0;
};

[[gnu::always_inline]] inline void gather(std::span<const StereoPoint> points, const Vec3* X, std::size_t base,
                                          bool prev_obs, Group* g) noexcept {
  g->live = static_cast<int>(std::min<std::size_t>(kLanes, points.size() - base));
  for (int k = 0; k < kLanes; ++k) {
    const std::size_t i = base + static_cast<std::size_t>(std::min(k, g->live - 1));
    const Vec3& x = X != nullptr ? X[i] : points[i].X_prev;
    const Vec4& o = prev_obs ? points[i].obs_prev : points[i].obs_cur;
    for (int c = 0; c < 3; ++c) g->X[c][k] = x(c);
    for (int c = 0; c < 4; ++c) g->obs[c][k] = o(c);
  }
}

[[gnu::always_inline]] inline bool all_live(M8 m, int live) noexcept {
  for (int k = 0; k < live; ++k) {
    if (m[k] == 0) return false;
  }
  return true;
}

// p = R X + t as the twin computes it (rows 0, 1 left to right; row 2 a0 + (a1 + a2)).
[[gnu::always_inline]] inline void transform(const Mat3& R, const Vec3& t, const D8 X[3], D8 p[3]) noexcept {
  p[0] = ((R(0, 0) * X[0] + R(0, 1) * X[1]) + R(0, 2) * X[2]) + t(0);
  p[1] = ((R(1, 0) * X[0] + R(1, 1) * X[1]) + R(1, 2) * X[2]) + t(1);
  p[2] = (R(2, 0) * X[0] + (R(2, 1) * X[1] + R(2, 2) * X[2])) + t(2);
}

// The residual obs - π(p) of both views (stereo_residual / project_stereo); valid where z >= kMinProjectionDepthM.
[[gnu::always_inline]] inline M8 residual(const RectifiedStereoCamera& cam, const D8 p[3], const D8 obs[4], D8 r[4],
                                          D8* inv_z_out = nullptr, D8* xl_out = nullptr, D8* xr_out = nullptr,
                                          D8* yn_out = nullptr) noexcept {
  const D8 z = p[2];
  const M8 valid = z >= kMinProjectionDepthM;
  const D8 inv_z = 1.0 / z;
  const double f = cam.f;
  const D8 xl = p[0] * inv_z;
  const D8 xr = (p[0] - cam.baseline_m) * inv_z;
  const D8 yn = p[1] * inv_z;
  r[0] = obs[0] - (f * xl + cam.cx);
  r[1] = obs[1] - (f * yn + cam.cy);
  r[2] = obs[2] - (f * xr + cam.cx);
  r[3] = obs[3] - (f * yn + cam.cy);
  if (inv_z_out != nullptr) {
    *inv_z_out = inv_z;
    *xl_out = xl;
    *xr_out = xr;
    *yn_out = yn;
  }
  return valid;
}

// |r|² as the twin sums it: (r0² + r2²) + (r1² + r3²).
[[gnu::always_inline]] inline D8 squared_norm4(const D8 r[4]) noexcept {
  return (r[0] * r[0] + r[2] * r[2]) + (r[1] * r[1] + r[3] * r[3]);
}

constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

double accumulate_impl(std::span<const StereoPoint> points, const RectifiedStereoCamera& cam, const Mat3& R,
                       const Vec3& t, Mat6* H_out, Vec6* b_out) noexcept {
  double H[21] = {};
  double b[6] = {};
  double cost = 0.0;
  const double f = cam.f;
  for (std::size_t base = 0; base < points.size(); base += kLanes) {
    Group g;
    gather(points, nullptr, base, false, &g);
    D8 p[3];
    transform(R, t, g.X, p);
    D8 r[4], inv_z, xl, xr, yn;
    if (!all_live(residual(cam, p, g.obs, r, &inv_z, &xl, &xr, &yn), g.live)) return kInf;
    const D8 cterm = ((r[0] * r[0] + r[1] * r[1]) + r[2] * r[2]) + r[3] * r[3];
    const D8 fz = f * inv_z;
    const D8 zero = D8{};
    const D8 a_lu[3] = {fz, zero, -fz * xl};
    const D8 a_v[3] = {zero, fz, -fz * yn};
    const D8 a_ru[3] = {fz, zero, -fz * xr};
    // [a, p × a] (the cross product as (p1 a2 - p2 a1, p2 a0 - p0 a2, p0 a1 - p1 a0)).
    D8 j_lu[6], j_v[6], j_ru[6];
    auto row = [&](const D8 a[3], D8 j[6]) {
      j[0] = a[0];
      j[1] = a[1];
      j[2] = a[2];
      j[3] = p[1] * a[2] - p[2] * a[1];
      j[4] = p[2] * a[0] - p[0] * a[2];
      j[5] = p[0] * a[1] - p[1] * a[0];
    };
    row(a_lu, j_lu);
    row(a_v, j_v);
    row(a_ru, j_ru);
    D8 T[21];
    for (int rr = 0; rr < 6; ++rr) {
      for (int c = rr; c < 6; ++c) T[up(rr, c)] = (j_lu[rr] * j_lu[c] + 2.0 * j_v[rr] * j_v[c]) + j_ru[rr] * j_ru[c];
    }
    const D8 r_vv = r[1] + r[3];
    D8 B[6];
    for (int rr = 0; rr < 6; ++rr) B[rr] = (j_lu[rr] * r[0] + j_v[rr] * r_vv) + j_ru[rr] * r[2];
    for (int k = 0; k < g.live; ++k) {
      cost += cterm[k];
      for (int e = 0; e < 21; ++e) H[e] += T[e][k];
      for (int e = 0; e < 6; ++e) b[e] += B[e][k];
    }
  }
  H_out->setZero();
  for (int rr = 0; rr < 6; ++rr) {
    for (int c = rr; c < 6; ++c) (*H_out)(rr, c) = H[up(rr, c)];
    (*b_out)(rr) = b[rr];
  }
  return std::isfinite(cost) ? cost : kInf;
}

double cost_impl(std::span<const StereoPoint> points, const RectifiedStereoCamera& cam, const Mat3& R,
                 const Vec3& t) noexcept {
  double cost = 0.0;
  for (std::size_t base = 0; base < points.size(); base += kLanes) {
    Group g;
    gather(points, nullptr, base, false, &g);
    D8 p[3];
    transform(R, t, g.X, p);
    D8 r[4];
    if (!all_live(residual(cam, p, g.obs, r), g.live)) return kInf;
    const D8 c = squared_norm4(r);
    for (int k = 0; k < g.live; ++k) cost += c[k];
  }
  return std::isfinite(cost) ? cost : kInf;
}

double joint_cost_impl(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                       const RectifiedStereoCamera& cam, const Mat3& R, const Vec3& t) noexcept {
  double cost = 0.0;
  for (std::size_t base = 0; base < points.size(); base += kLanes) {
    Group prev, cur;
    gather(points, X.data(), base, true, &prev);
    gather(points, X.data(), base, false, &cur);
    D8 r_prev[4], r_cur[4], p[3];
    const M8 valid_prev = residual(cam, prev.X, prev.obs, r_prev);
    transform(R, t, cur.X, p);
    const M8 valid_cur = residual(cam, p, cur.obs, r_cur);
    if (!all_live(valid_prev & valid_cur, prev.live)) return kInf;
    const D8 a = squared_norm4(r_prev);
    const D8 c = squared_norm4(r_cur);
    for (int k = 0; k < prev.live; ++k) cost = (cost + a[k]) + c[k];
  }
  return std::isfinite(cost) ? cost : kInf;
}
