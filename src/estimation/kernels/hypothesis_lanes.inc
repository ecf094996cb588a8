// The lane kernel(s) of hypothesis_lanes.cpp, included there twice: under `#pragma GCC target`
// "arch=x86-64-v4" (namespace v4) and "arch=x86-64-v3" (namespace v3) (isa_builds.inc). A target
// attribute on a wrapper would not do: GCC lowers generic vector comparisons to scalar code before
// inlining.

constexpr int kLanes = static_cast<int>(kHypothesisLanes);
using D8 = double __attribute__((vector_size(64)));
using M8 = long long __attribute__((vector_size(64)));  // -1 (true) / 0 per lane
static_assert(sizeof(D8) == kHypothesisLanes * sizeof(double));

constexpr double kInf = std::numeric_limits<double>::infinity();

[[gnu::always_inline]] inline D8 splat(double v) noexcept { return D8{v, v, v, v, v, v, v, v}; }  // keeps -0.0
[[gnu::always_inline]] inline D8 sqrt8(D8 v) noexcept {
  for (int k = 0; k < kLanes; ++k) v[k] = std::sqrt(v[k]);
  return v;
}
[[gnu::always_inline]] inline D8 select(M8 m, D8 a, D8 b) noexcept { return m ? a : b; }
[[gnu::always_inline]] inline M8 is_finite(D8 v) noexcept { return (v == v) & (v != kInf) & (v != -kInf); }
[[gnu::always_inline]] inline bool any(M8 m) noexcept {
  long long r = 0;
  for (int k = 0; k < kLanes; ++k) r |= m[k];
  return r != 0;
}

// The three points of each lane's sample: X_prev (x, y, z) and obs_cur (u_L, v_L, u_R, v_R).
struct Samples {
  D8 X[3][3];
  D8 obs[3][4];
};

struct Pose {
  D8 R[3][3];
  D8 t[3];
};

// p = R X + t as the twin (hypothesis_solve.cpp) computes it: rows 0 and 1 summed left to right, row 2
// as a0 + (a1 + a2).
[[gnu::always_inline]] inline void transform(const Pose& T, const D8 X[3], D8 p[3]) noexcept {
  p[0] = ((T.R[0][0] * X[0] + T.R[0][1] * X[1]) + T.R[0][2] * X[2]) + T.t[0];
  p[1] = ((T.R[1][0] * X[0] + T.R[1][1] * X[1]) + T.R[1][2] * X[2]) + T.t[1];
  p[2] = (T.R[2][0] * X[0] + (T.R[2][1] * X[1] + T.R[2][2] * X[2])) + T.t[2];
}

// The twin's accumulate(): the cost and the upper triangle of H (row-major r <= c, 21
// entries) and b; cost +inf in a lane where a point is not in front of the camera or it is not finite.
[[gnu::always_inline]] inline D8 accumulate(const Samples& s, const RectifiedStereoCamera& cam, const Pose& T, D8 H[21],
                                            D8 b[6]) noexcept {
  for (int k = 0; k < 21; ++k) H[k] = D8{};
  for (int k = 0; k < 6; ++k) b[k] = D8{};
  D8 cost = D8{};
  M8 valid = ~M8{};
  const double f = cam.f;
  for (int i = 0; i < 3; ++i) {
    D8 p[3];
    transform(T, s.X[i], p);
    const D8 z = p[2];
    valid &= z >= kMinProjectionDepthM;
    const D8 inv_z = 1.0 / z;
    const D8 xl = p[0] * inv_z;
    const D8 xr = (p[0] - cam.baseline_m) * inv_z;
    const D8 yn = p[1] * inv_z;
    const D8 r_lu = s.obs[i][0] - (f * xl + cam.cx);
    const D8 r_v = s.obs[i][1] - (f * yn + cam.cy);
    const D8 r_ru = s.obs[i][2] - (f * xr + cam.cx);
    const D8 r_rv = s.obs[i][3] - (f * yn + cam.cy);
    cost += ((r_lu * r_lu + r_v * r_v) + r_ru * r_ru) + r_rv * r_rv;
    const D8 fz = f * inv_z;
    const D8 zero = D8{};
    const D8 a_lu[3] = {fz, zero, -fz * xl};
    const D8 a_v[3] = {zero, fz, -fz * yn};
    const D8 a_ru[3] = {fz, zero, -fz * xr};
    // [a, p × a] (the cross product as (p1 a2 - p2 a1, p2 a0 - p0 a2, p0 a1 - p1 a0)).
    auto row = [&](const D8 a[3], D8 j[6]) {
      j[0] = a[0];
      j[1] = a[1];
      j[2] = a[2];
      j[3] = p[1] * a[2] - p[2] * a[1];
      j[4] = p[2] * a[0] - p[0] * a[2];
      j[5] = p[0] * a[1] - p[1] * a[0];
    };
    D8 j_lu[6], j_v[6], j_ru[6];
    row(a_lu, j_lu);
    row(a_v, j_v);
    row(a_ru, j_ru);
    int k = 0;
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c, ++k) {
        H[k] += (j_lu[r] * j_lu[c] + 2.0 * j_v[r] * j_v[c]) + j_ru[r] * j_ru[c];
      }
    }
    const D8 r_vv = r_v + r_rv;
    for (int r = 0; r < 6; ++r) b[r] += (j_lu[r] * r_lu + j_v[r] * r_vv) + j_ru[r] * r_ru;
  }
  return select(valid & is_finite(cost), cost, splat(kInf));
}

// Index of H(r, c), r <= c, in the row-major upper triangle.
constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

// The twin's solve_ldlt6 (unpivoted LDLᵀ of the upper triangle, H δ = b); the mask says
// where it succeeded.
[[gnu::always_inline]] inline M8 solve_ldlt6(const D8 H[21], const D8 b[6], D8 x[6]) noexcept {
  D8 h_max = H[up(0, 0)];
  for (int j = 1; j < 6; ++j) h_max = select(H[up(j, j)] > h_max, H[up(j, j)], h_max);
  M8 ok = (h_max > 0.0) & is_finite(h_max);
  // A NaN anywhere on the diagonal fails (the scalar code fails on it through a pivot as well).
  for (int j = 0; j < 6; ++j) ok &= H[up(j, j)] == H[up(j, j)];
  const D8 min_pivot = kRelativePivotTolerance * h_max;
  D8 L[6][6];
  D8 D[6];
  for (int j = 0; j < 6; ++j) {
    D8 d = H[up(j, j)];
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    ok &= d > min_pivot;
    D[j] = d;
    const D8 inv_d = 1.0 / d;
    for (int i = j + 1; i < 6; ++i) {
      D8 v = H[up(j, i)];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k] * D[k];
      L[i][j] = v * inv_d;
    }
  }
  D8 y[6];
  for (int i = 0; i < 6; ++i) {
    D8 v = b[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v;
  }
  for (int i = 0; i < 6; ++i) y[i] /= D[i];
  for (int i = 5; i >= 0; --i) {
    D8 v = y[i];
    for (int k = i + 1; k < 6; ++k) v -= L[k][i] * x[k];
    x[i] = v;
  }
  for (int i = 0; i < 6; ++i) ok &= is_finite(x[i]);
  return ok;
}

// The twin's apply_update: T ← exp(δ) T (|ω|² left to right, products as in transform()); sin and
// cos per lane through libm, only where the twin calls them.
[[gnu::always_inline]] inline void apply_update(const D8 delta[6], const Pose& T, M8 lanes, Pose* out) noexcept {
  const D8 nu[3] = {delta[0], delta[1], delta[2]};
  const D8 om[3] = {delta[3], delta[4], delta[5]};
  const D8 theta_sq = (om[0] * om[0] + om[1] * om[1]) + om[2] * om[2];
  const M8 small = theta_sq < 1e-8;
  const D8 theta = sqrt8(theta_sq);
  D8 sn = D8{};
  D8 cs = D8{};
  for (int k = 0; k < kLanes; ++k) {
    if (lanes[k] != 0 && small[k] == 0) {
      const double th = theta[k];
      const double s1 = std::sin(th);
      const double c1 = std::cos(th);
      sn[k] = s1;
      cs[k] = c1;
    }
  }
  const D8 a = select(small, 1.0 - theta_sq / 6.0, sn / theta);
  const D8 b = select(small, 0.5 - theta_sq / 24.0, (1.0 - cs) / theta_sq);
  const D8 c = select(small, 1.0 / 6.0 - theta_sq / 120.0, (theta - sn) / (theta_sq * theta));
  const D8 zero = D8{};
  const D8 W[3][3] = {{zero, -om[2], om[1]}, {om[2], zero, -om[0]}, {-om[1], om[0], zero}};
  D8 dR[3][3], V[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) {
      const double id = r == q ? 1.0 : 0.0;
      const D8 w2 = om[r] * om[q] - theta_sq * id;
      dR[r][q] = (id + a * W[r][q]) + b * w2;
      V[r][q] = (id + b * W[r][q]) + c * w2;
    }
  }
  for (int q = 0; q < 3; ++q) {
    for (int r = 0; r < 2; ++r) out->R[r][q] = (dR[r][0] * T.R[0][q] + dR[r][1] * T.R[1][q]) + dR[r][2] * T.R[2][q];
    out->R[2][q] = dR[2][0] * T.R[0][q] + (dR[2][1] * T.R[1][q] + dR[2][2] * T.R[2][q]);
  }
  for (int r = 0; r < 2; ++r) {
    out->t[r] = ((dR[r][0] * T.t[0] + dR[r][1] * T.t[1]) + dR[r][2] * T.t[2]) +
                ((V[r][0] * nu[0] + V[r][1] * nu[1]) + V[r][2] * nu[2]);
  }
  out->t[2] = (dR[2][0] * T.t[0] + (dR[2][1] * T.t[1] + dR[2][2] * T.t[2])) +
              (V[2][0] * nu[0] + (V[2][1] * nu[1] + V[2][2] * nu[2]));
}

// The twin's cost_at: Σ |r|², each as (r0² + r2²) + (r1² + r3²); +inf where a point cannot be
// projected or the sum is not finite.
[[gnu::always_inline]] inline D8 cost_at(const Samples& s, const RectifiedStereoCamera& cam, const Pose& T) noexcept {
  D8 cost = D8{};
  M8 valid = ~M8{};
  const double f = cam.f;
  for (int i = 0; i < 3; ++i) {
    D8 p[3];
    transform(T, s.X[i], p);
    const D8 z = p[2];
    valid &= z >= kMinProjectionDepthM;
    const D8 inv_z = 1.0 / z;
    const D8 xl = p[0] * inv_z;
    const D8 xr = (p[0] - cam.baseline_m) * inv_z;
    const D8 yn = p[1] * inv_z;
    const D8 r0 = s.obs[i][0] - (f * xl + cam.cx);
    const D8 r1 = s.obs[i][1] - (f * yn + cam.cy);
    const D8 r2 = s.obs[i][2] - (f * xr + cam.cx);
    const D8 r3 = s.obs[i][3] - (f * yn + cam.cy);
    cost += (r0 * r0 + r2 * r2) + (r1 * r1 + r3 * r3);
  }
  return select(valid & is_finite(cost), cost, splat(kInf));
}

[[gnu::always_inline]] inline void copy_pose(const Pose& from, M8 m, Pose* to) noexcept {
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) to->R[r][q] = select(m, from.R[r][q], to->R[r][q]);
    to->t[r] = select(m, from.t[r], to->t[r]);
  }
}

// Loads sample `sample` into lane k.
[[gnu::always_inline]] inline void load_lane(const std::array<const StereoPoint*, 3>& sample, int k,
                                             Samples* s) noexcept {
  for (int i = 0; i < 3; ++i) {
    for (int c = 0; c < 3; ++c) s->X[i][c][k] = sample[static_cast<std::size_t>(i)]->X_prev(c);
    for (int c = 0; c < 4; ++c) s->obs[i][c][k] = sample[static_cast<std::size_t>(i)]->obs_cur(c);
  }
}

// The result of lane k's ended solve: its start cost, and unless it failed (or its pose is not
// finite) its status, pose, cost and iterations.
[[gnu::always_inline]] inline void finish_lane(int k, const Pose& T, D8 cost, D8 cost_init, M8 iterations, M8 failed,
                                               M8 converged, M8 stalled, SolverResult* res) noexcept {
  res->cost = cost_init[k];
  if (failed[k] == 0) {
    Mat3 R;
    Vec3 t;
    for (int r = 0; r < 3; ++r) {
      for (int q = 0; q < 3; ++q) R(r, q) = T.R[r][q][k];
      t(r) = T.t[r][k];
    }
    if (R.allFinite() && t.allFinite()) {
      res->status = converged[k] != 0 ? SolverStatus::Converged
                    : stalled[k] != 0 ? SolverStatus::Stalled
                                      : SolverStatus::MaxIterations;
      res->T_cur_prev = SE3(nearest_so3(R), t);
      res->cost = cost[k];
      res->iterations = static_cast<std::uint32_t>(iterations[k]);
    }
  }
}

// All samples through 8 lanes, each lane taking the next sample as soon as its solve has ended (a
// lane's state machine is the scalar solve_pose's control flow; the lanes never interact). A new
// lane's first step evaluates the cost and normal equations at T_init (the scalar solver's start),
// through the same accumulate() as the other lanes' steps at their updated poses.
void solve_impl(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept {
  const std::size_t count = samples.size();
  if (count == 0) return;
  const bool init_finite = T_init.translation().allFinite() && T_init.so3().quaternion().coeffs().allFinite();
  for (std::size_t j = 0; j < count; ++j) {
    out[j] = SolverResult{};
    out[j].T_cur_prev = init_finite ? T_init : SE3();
  }
  if (!init_finite) return;

  Pose prior;
  const Mat3 R0 = T_init.rotation_matrix();
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) prior.R[r][q] = splat(R0(r, q));
    prior.t[r] = splat(T_init.translation()(r));
  }
  Samples s;
  std::size_t lane_sample[kLanes];
  M8 busy = M8{};
  M8 fresh = M8{};  // loaded, not yet evaluated at T_init
  std::size_t next = 0;
  for (int k = 0; k < kLanes; ++k) {
    if (next < count) {
      load_lane(samples[next], k, &s);
      lane_sample[k] = next++;
      busy[k] = -1;
      fresh[k] = -1;
    } else {
      load_lane(samples[0], k, &s);  // an idle lane computes on a copy, never read
    }
  }
  Pose T = prior;
  D8 H[21] = {}, b[6] = {};
  D8 cost = D8{};
  D8 cost_init = D8{};
  M8 iterations = M8{};
  while (any(busy)) {
    const M8 active = busy & ~fresh;
    D8 delta[6];
    const M8 solved = solve_ldlt6(H, b, delta);
    M8 done_failed = active & ~solved;
    const M8 stepping = active & solved;
    // |δ| as the twin computes it: sqrt((δ0² + (δ2² + δ4²)) + (δ1² + (δ3² + δ5²))).
    const D8 norm_sq = (delta[0] * delta[0] + (delta[2] * delta[2] + delta[4] * delta[4])) +
                       (delta[1] * delta[1] + (delta[3] * delta[3] + delta[5] * delta[5]));
    const M8 small = stepping & (sqrt8(norm_sq) < convergence_step);
    const M8 step = stepping & ~small;
    iterations -= stepping;
    Pose T_new;
    apply_update(delta, T, stepping, &T_new);
    M8 done_converged = M8{};
    if (any(small)) {
      const D8 cost_new = cost_at(s, camera, T_new);
      const M8 take = small & (cost_new <= cost);
      copy_pose(T_new, take, &T);
      cost = select(take, cost_new, cost);
      done_converged = small;
    }
    M8 done_stalled = M8{};
    M8 done_max = M8{};
    if (any(step | fresh)) {
      Pose T_eval = T_new;
      copy_pose(prior, fresh, &T_eval);
      D8 H_new[21], b_new[6];
      const D8 cost_new = accumulate(s, camera, T_eval, H_new, b_new);
      // Fresh lanes: the start of solve_pose (an infinite cost there fails it).
      const M8 started = fresh & is_finite(cost_new);
      done_failed |= fresh & ~started;
      const M8 take = (step & (cost_new <= cost)) | started;
      copy_pose(T_eval, take, &T);
      cost = select(take, cost_new, cost);
      cost_init = select(fresh, cost_new, cost_init);
      for (int e = 0; e < 21; ++e) H[e] = select(take, H_new[e], H[e]);
      for (int e = 0; e < 6; ++e) b[e] = select(take, b_new[e], b[e]);
      done_stalled = step & ~take;
      iterations = fresh ? M8{} : iterations;
      done_max = ((step & take) | started) & (iterations >= max_iterations);
    }
    fresh = M8{};
    const M8 done = busy & (done_failed | done_converged | done_stalled | done_max);
    if (!any(done)) continue;
    for (int k = 0; k < kLanes; ++k) {
      if (done[k] == 0) continue;
      finish_lane(k, T, cost, cost_init, iterations, done_failed, done_converged, done_stalled, &out[lane_sample[k]]);
      if (next < count) {  // the lane takes the next sample
        load_lane(samples[next], k, &s);
        lane_sample[k] = next++;
        fresh[k] = -1;
      } else {
        busy[k] = 0;
      }
    }
  }
}
