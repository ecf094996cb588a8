// The lane kernel(s) of joint_lanes.cpp, included there twice: under `#pragma GCC target`
// "arch=x86-64-v4" (namespace v4) and "arch=x86-64-v3" (namespace v3) (isa_builds.inc). A target
// attribute on a wrapper would not do: GCC lowers generic vector comparisons to scalar code before
// inlining.

constexpr int kLanes = 8;
using D8 = double __attribute__((vector_size(64)));
using M8 = long long __attribute__((vector_size(64)));  // -1 (true) / 0 per lane
static_assert(sizeof(D8) == kLanes * sizeof(double));

// Per group of 8 points in JointBlocks::data: H_XX⁻¹ (row-major 9), H_δX (row-major 6×3: 18), b_X (3).
constexpr std::size_t kHi = 0;
constexpr std::size_t kHpX = 9;
constexpr std::size_t kBX = 27;
constexpr std::size_t kBlock = 30;

// Index of S(r, c), r <= c, in the row-major upper triangle.
constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

// The twin's orders (joint_step.cpp): a product with an inner dimension of 3 sums left to right,
// except the third row of a Mat3 * Vec3 product, a0 + (a1 + a2); a transposed product with an inner
// dimension of 4 sums (a0 + a2) + (a1 + a3).
[[gnu::always_inline]] inline D8 seq3(D8 a0, D8 a1, D8 a2) noexcept { return (a0 + a1) + a2; }
[[gnu::always_inline]] inline D8 half3(D8 a0, D8 a1, D8 a2) noexcept { return a0 + (a1 + a2); }
[[gnu::always_inline]] inline D8 pair4(D8 a0, D8 a1, D8 a2, D8 a3) noexcept { return (a0 + a2) + (a1 + a3); }

[[gnu::always_inline]] inline D8 select(M8 m, D8 a, D8 b) noexcept { return m ? a : b; }
[[gnu::always_inline]] inline void swap_if(M8 m, D8& a, D8& b) noexcept {
  const D8 a0 = a;
  a = m ? b : a;
  b = m ? a0 : b;
}
[[gnu::always_inline]] inline D8 abs8(D8 v) noexcept {
  M8 bits;
  __builtin_memcpy(&bits, &v, sizeof v);
  bits &= 0x7fffffffffffffffLL;
  __builtin_memcpy(&v, &bits, sizeof v);
  return v;
}

// ldlt_inverse3 (small_solve.cpp) in lanes: the same operations on the same values, with the pivot
// swaps applied per lane by selects (at most one swap per step and lane). m holds the lower
// triangle m[r][c], r >= c; the mask says where every pivot was positive.
[[gnu::always_inline]] inline M8 ldlt_inverse3_lanes(D8 m[3][3], D8 inv[3][3]) noexcept {
  // k = 0: the largest of |m00|, |m11|, |m22| (the first on ties).
  const D8 d0 = abs8(m[0][0]), d1 = abs8(m[1][1]), d2 = abs8(m[2][2]);
  const M8 gt1 = d1 > d0;
  const M8 p0_is_2 = d2 > select(gt1, d1, d0);
  const M8 p0_is_1 = gt1 & ~p0_is_2;
  swap_if(p0_is_1, m[2][0], m[2][1]);  // p = 1: col(0).tail(1) <-> col(1).tail(1)
  swap_if(p0_is_1, m[0][0], m[1][1]);
  swap_if(p0_is_2, m[0][0], m[2][2]);  // p = 2: the diagonal, then m[1][0] <-> m[2][1]
  swap_if(p0_is_2, m[1][0], m[2][1]);
  M8 ok = m[0][0] > 0.0;
  m[1][0] /= m[0][0];
  m[2][0] /= m[0][0];
  // k = 1: |m11| against |m22|.
  const M8 p1_is_2 = abs8(m[2][2]) > abs8(m[1][1]);
  swap_if(p1_is_2, m[1][0], m[2][0]);
  swap_if(p1_is_2, m[1][1], m[2][2]);
  {
    const D8 temp0 = m[0][0] * m[1][0];
    m[1][1] -= m[1][0] * temp0;
    m[2][1] -= m[2][0] * temp0;
  }
  ok &= m[1][1] > 0.0;
  m[2][1] /= m[1][1];
  // k = 2.
  {
    const D8 temp0 = m[0][0] * m[2][0];
    const D8 temp1 = m[1][1] * m[2][1];
    D8 dot = m[2][0] * temp0;
    dot += m[2][1] * temp1;
    m[2][2] -= dot;
  }
  ok &= m[2][2] > 0.0;
  // x = P I, L⁻¹, D⁻¹, L⁻ᵀ per column, then Pᵀ.
  const D8 one = D8{} + 1.0, zero = D8{};
  D8 x[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) x[r][c] = r == c ? one : zero;
  }
  for (int c = 0; c < 3; ++c) {
    swap_if(p0_is_1, x[0][c], x[1][c]);
    swap_if(p0_is_2, x[0][c], x[2][c]);
    swap_if(p1_is_2, x[1][c], x[2][c]);
  }
  constexpr double kTolerance = std::numeric_limits<double>::min();
  for (int c = 0; c < 3; ++c) {
    for (int i = 0; i < 3; ++i) {
      const D8 b = x[i][c];
      for (int r = i + 1; r < 3; ++r) x[r][c] -= b * m[r][i];
    }
    for (int i = 0; i < 3; ++i) x[i][c] = select(abs8(m[i][i]) > kTolerance, x[i][c] / m[i][i], zero);
    for (int i = 2; i >= 0; --i) {
      D8 b = zero;
      for (int r = i + 1; r < 3; ++r) b += m[r][i] * x[r][c];
      x[i][c] = x[i][c] - b;
    }
  }
  for (int c = 0; c < 3; ++c) {
    swap_if(p1_is_2, x[1][c], x[2][c]);
    swap_if(p0_is_2, x[0][c], x[2][c]);
    swap_if(p0_is_1, x[0][c], x[1][c]);
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) inv[r][c] = x[r][c];
  }
  return ok;
}

// The twin's project(): both rectified views of p and d pred / d p (4×3).
struct Projection {
  D8 pred[4];
  D8 J[4][3];
  M8 valid;
};

[[gnu::always_inline]] inline void project(const RectifiedStereoCamera& cam, const D8 p[3], Projection* out) noexcept {
  const D8 z = p[2];
  out->valid = z >= kMinProjectionDepthM;
  const D8 inv_z = 1.0 / z;
  const double f = cam.f;
  const D8 xl = p[0] * inv_z;
  const D8 xr = (p[0] - cam.baseline_m) * inv_z;
  const D8 yn = p[1] * inv_z;
  out->pred[0] = f * xl + cam.cx;
  out->pred[1] = f * yn + cam.cy;
  out->pred[2] = f * xr + cam.cx;
  out->pred[3] = out->pred[1];
  const D8 fz = f * inv_z;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 3; ++c) out->J[r][c] = D8{};
  }
  out->J[0][0] = fz;
  out->J[0][2] = -fz * xl;
  out->J[1][1] = fz;
  out->J[1][2] = -fz * yn;
  out->J[2][0] = fz;
  out->J[2][2] = -fz * xr;
  out->J[3][1] = fz;
  out->J[3][2] = -fz * yn;
}

// One group's per-point terms: J_δᵀJ_δ (A, upper triangle) and J_δᵀ r (a), H_XX (lower triangle), H_δX
// and b_X. False if a live lane cannot be projected in either frame.
struct GroupTerms {
  D8 A[21], a[6], HXX[3][3], HpX[6][3], bX[3];
};
[[gnu::always_inline]] inline bool group_terms(const D8 Xl[3], const D8 obs_prev[4], const D8 obs_cur[4], int live,
                                               const RectifiedStereoCamera& cam, const double Rm[3][3], const Vec3& t,
                                               GroupTerms* o) noexcept {
  Projection prev, cur;
  project(cam, Xl, &prev);
  // p = R X + t (Mat3 * Vec3 + Vec3: rows 0 and 1 left to right, row 2 as a0 + (a1 + a2)).
  D8 p[3];
  p[0] = seq3(Rm[0][0] * Xl[0], Rm[0][1] * Xl[1], Rm[0][2] * Xl[2]) + t(0);
  p[1] = seq3(Rm[1][0] * Xl[0], Rm[1][1] * Xl[1], Rm[1][2] * Xl[2]) + t(1);
  p[2] = half3(Rm[2][0] * Xl[0], Rm[2][1] * Xl[1], Rm[2][2] * Xl[2]) + t(2);
  project(cam, p, &cur);
  const M8 valid = prev.valid & cur.valid;
  for (int k = 0; k < live; ++k) {
    if (valid[k] == 0) return false;
  }
  D8 r_prev[4], r_cur[4];
  for (int c = 0; c < 4; ++c) {
    r_prev[c] = obs_prev[c] - prev.pred[c];
    r_cur[c] = obs_cur[c] - cur.pred[c];
  }
  // J_δ = [J_cur | -J_cur p^], J_X = J_cur R.
  const D8 zero = D8{};
  const D8 P[3][3] = {{zero, -p[2], p[1]}, {p[2], zero, -p[0]}, {-p[1], p[0], zero}};
  D8 Jm[4][6], Jp[4][3];
  for (int r = 0; r < 4; ++r) {
    const D8 n0 = -cur.J[r][0], n1 = -cur.J[r][1], n2 = -cur.J[r][2];
    for (int c = 0; c < 3; ++c) {
      Jm[r][c] = cur.J[r][c];
      Jm[r][3 + c] = seq3(n0 * P[0][c], n1 * P[1][c], n2 * P[2][c]);
      Jp[r][c] = seq3(cur.J[r][0] * Rm[0][c], cur.J[r][1] * Rm[1][c], cur.J[r][2] * Rm[2][c]);
    }
  }
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) {
      o->A[up(r, c)] = pair4(Jm[0][r] * Jm[0][c], Jm[1][r] * Jm[1][c], Jm[2][r] * Jm[2][c], Jm[3][r] * Jm[3][c]);
    }
    o->a[r] = pair4(Jm[0][r] * r_cur[0], Jm[1][r] * r_cur[1], Jm[2][r] * r_cur[2], Jm[3][r] * r_cur[3]);
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c <= r; ++c) {  // the lower triangle: all the LDLᵀ reads
      o->HXX[r][c] = pair4(prev.J[0][r] * prev.J[0][c], prev.J[1][r] * prev.J[1][c], prev.J[2][r] * prev.J[2][c],
                           prev.J[3][r] * prev.J[3][c]) +
                     pair4(Jp[0][r] * Jp[0][c], Jp[1][r] * Jp[1][c], Jp[2][r] * Jp[2][c], Jp[3][r] * Jp[3][c]);
    }
  }
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 3; ++c) {
      o->HpX[r][c] = pair4(Jm[0][r] * Jp[0][c], Jm[1][r] * Jp[1][c], Jm[2][r] * Jp[2][c], Jm[3][r] * Jp[3][c]);
    }
  }
  for (int r = 0; r < 3; ++r) {
    o->bX[r] =
        pair4(prev.J[0][r] * r_prev[0], prev.J[1][r] * r_prev[1], prev.J[2][r] * r_prev[2], prev.J[3][r] * r_prev[3]) +
        pair4(Jp[0][r] * r_cur[0], Jp[1][r] * r_cur[1], Jp[2][r] * r_cur[2], Jp[3][r] * r_cur[3]);
  }
  return true;
}

bool reduced_impl(std::span<const StereoPoint> points, const std::vector<Vec3>& X, const RectifiedStereoCamera& cam,
                  const Mat3& R, const Vec3& t, JointBlocks* blocks, Mat6* S_out, Vec6* g_out) noexcept {
  const std::size_t n = points.size();
  const std::size_t groups = (n + kLanes - 1) / kLanes;
  blocks->points = n;
  blocks->data.resize(groups * kBlock * kLanes);
  double S[21] = {};
  double g[6] = {};
  double Rm[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rm[r][c] = R(r, c);
  }
  for (std::size_t grp = 0; grp < groups; ++grp) {
    const std::size_t base = grp * kLanes;
    const int live = static_cast<int>(std::min<std::size_t>(kLanes, n - base));
    D8 Xl[3], obs_prev[4], obs_cur[4];
    for (int k = 0; k < kLanes; ++k) {
      const std::size_t i = base + static_cast<std::size_t>(std::min(k, live - 1));  // padding: a copy
      for (int c = 0; c < 3; ++c) Xl[c][k] = X[i](c);
      for (int c = 0; c < 4; ++c) {
        obs_prev[c][k] = points[i].obs_prev(c);
        obs_cur[c][k] = points[i].obs_cur(c);
      }
    }
    GroupTerms q;
    if (!group_terms(Xl, obs_prev, obs_cur, live, cam, Rm, t, &q)) return false;
    const D8(&A)[21] = q.A;
    const D8(&a)[6] = q.a;
    const D8(&HpX)[6][3] = q.HpX;
    const D8(&bX)[3] = q.bX;
    D8 Hi[3][3];
    const M8 inverted = ldlt_inverse3_lanes(q.HXX, Hi);
    for (int k = 0; k < live; ++k) {
      if (inverted[k] == 0) return false;
    }
    // S -= (H_δX H_XX⁻¹) H_δXᵀ, g -= H_δX (H_XX⁻¹ b_X).
    D8 T[6][3];
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 3; ++c) T[r][c] = seq3(HpX[r][0] * Hi[0][c], HpX[r][1] * Hi[1][c], HpX[r][2] * Hi[2][c]);
    }
    D8 B[21];
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) B[up(r, c)] = seq3(T[r][0] * HpX[c][0], T[r][1] * HpX[c][1], T[r][2] * HpX[c][2]);
    }
    D8 v[3];
    v[0] = seq3(Hi[0][0] * bX[0], Hi[0][1] * bX[1], Hi[0][2] * bX[2]);
    v[1] = seq3(Hi[1][0] * bX[0], Hi[1][1] * bX[1], Hi[1][2] * bX[2]);
    v[2] = half3(Hi[2][0] * bX[0], Hi[2][1] * bX[1], Hi[2][2] * bX[2]);
    D8 bb[6];
    for (int r = 0; r < 6; ++r) bb[r] = seq3(HpX[r][0] * v[0], HpX[r][1] * v[1], HpX[r][2] * v[2]);
    // Point by point, in input order: S += J_δᵀJ_δ, then S -= the Schur term (and g alike).
    for (int k = 0; k < live; ++k) {
      for (int e = 0; e < 21; ++e) S[e] = (S[e] + A[e][k]) - B[e][k];
      for (int e = 0; e < 6; ++e) g[e] = (g[e] + a[e][k]) - bb[e][k];
    }
    double* blk = blocks->data.data() + grp * kBlock * kLanes;
    auto store = [&](std::size_t slot, const D8& value) {
      __builtin_memcpy(blk + slot * kLanes, &value, sizeof value);
    };
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) store(kHi + static_cast<std::size_t>(r * 3 + c), Hi[r][c]);
      store(kBX + static_cast<std::size_t>(r), bX[r]);
    }
    for (int r = 0; r < 6; ++r) {
      for (int c = 0; c < 3; ++c) store(kHpX + static_cast<std::size_t>(r * 3 + c), HpX[r][c]);
    }
  }
  S_out->setZero();
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) (*S_out)(r, c) = S[up(r, c)];
    (*g_out)(r) = g[r];
  }
  return true;
}

void ldlt_lanes_impl(std::span<const Mat3> A, Mat3* inverse, bool* ok) noexcept {
  D8 m[3][3], inv[3][3];
  for (int k = 0; k < kLanes; ++k) {
    const Mat3& a = A[static_cast<std::size_t>(std::min<int>(k, static_cast<int>(A.size()) - 1))];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) m[r][c][k] = a(r, c);
    }
  }
  const M8 good = ldlt_inverse3_lanes(m, inv);
  for (std::size_t k = 0; k < A.size(); ++k) {
    ok[k] = good[k] != 0;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) inverse[k](r, c) = inv[r][c][static_cast<int>(k)];
    }
  }
}

// ΔX = H_XX⁻¹ (b_X - H_δXᵀ δ) per point, 8 points per step from the lane-major blocks (the twin's orders:
// the inner dimension of 6 as (t0 + (t2 + t4)) + (t1 + (t3 + t5)), then Mat3 * Vec3).
void back_substitute_impl(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  dX->resize(blocks.points);
  const std::size_t groups = (blocks.points + kLanes - 1) / kLanes;
  for (std::size_t grp = 0; grp < groups; ++grp) {
    const double* blk = blocks.data.data() + grp * kBlock * kLanes;
    auto at = [&](std::size_t slot) {
      D8 v;
      __builtin_memcpy(&v, blk + slot * kLanes, sizeof v);
      return v;
    };
    D8 y[3];
    for (std::size_t c = 0; c < 3; ++c) {
      D8 tk[6];
      for (std::size_t k = 0; k < 6; ++k) tk[k] = at(kHpX + k * 3 + c) * delta(static_cast<Eigen::Index>(k));
      y[c] = at(kBX + c) - ((tk[0] + (tk[2] + tk[4])) + (tk[1] + (tk[3] + tk[5])));
    }
    const D8 o0 = (at(kHi + 0) * y[0] + at(kHi + 1) * y[1]) + at(kHi + 2) * y[2];
    const D8 o1 = (at(kHi + 3) * y[0] + at(kHi + 4) * y[1]) + at(kHi + 5) * y[2];
    const D8 o2 = at(kHi + 6) * y[0] + (at(kHi + 7) * y[1] + at(kHi + 8) * y[2]);
    const std::size_t base = grp * kLanes;
    const int live = static_cast<int>(std::min<std::size_t>(kLanes, blocks.points - base));
    for (int k = 0; k < live; ++k) (*dX)[base + static_cast<std::size_t>(k)] = Vec3(o0[k], o1[k], o2[k]);
  }
}
