// The plain C++ twin of the RANSAC hypothesis kernel (hypothesis_lanes.hpp; kernels/hypothesis_lanes.inc
// must equal it bit for bit): solve_pose on one 3-point sample without step halving, each operation in
// the order written here.
#include <cmath>
#include <limits>

#include "esvo/estimation/hypothesis_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Pose {
  double R[3][3];
  double t[3];
};

// p = R X + t: rows 0 and 1 summed left to right, row 2 as a0 + (a1 + a2).
void transform(const Pose& T, const Vec3& X, double p[3]) noexcept {
  p[0] = ((T.R[0][0] * X(0) + T.R[0][1] * X(1)) + T.R[0][2] * X(2)) + T.t[0];
  p[1] = ((T.R[1][0] * X(0) + T.R[1][1] * X(1)) + T.R[1][2] * X(2)) + T.t[1];
  p[2] = (T.R[2][0] * X(0) + (T.R[2][1] * X(1) + T.R[2][2] * X(2))) + T.t[2];
}

// A sample point under T: its camera-frame position, normalised coordinates and the four residuals
// (left u, v, right u, v) against its current observations.
struct Projected {
  double p[3];
  double inv_z, xl, xr, yn;
  double r[4];
  bool in_front;
};

Projected project(const StereoPoint& point, const RectifiedStereoCamera& cam, const Pose& T) noexcept {
  Projected q;
  transform(T, point.X_prev, q.p);
  q.in_front = q.p[2] >= kMinProjectionDepthM;
  q.inv_z = 1.0 / q.p[2];
  q.xl = q.p[0] * q.inv_z;
  q.xr = (q.p[0] - cam.baseline_m) * q.inv_z;
  q.yn = q.p[1] * q.inv_z;
  const Vec4& obs = point.obs_cur;
  q.r[0] = obs(0) - (cam.f * q.xl + cam.cx);
  q.r[1] = obs(1) - (cam.f * q.yn + cam.cy);
  q.r[2] = obs(2) - (cam.f * q.xr + cam.cx);
  q.r[3] = obs(3) - (cam.f * q.yn + cam.cy);
  return q;
}

constexpr int up(int r, int c) noexcept { return r * 6 - r * (r - 1) / 2 + (c - r); }

// The cost Σ |r|² ((r_lu² + r_v²) + r_ru²) + r_rv² and the upper triangle of H (21) and b; +inf if a
// point is not in front of the camera or the cost is not finite.
double accumulate(const std::array<const StereoPoint*, 3>& s, const RectifiedStereoCamera& cam, const Pose& T,
                  double H[21], double b[6]) noexcept {
  for (int k = 0; k < 21; ++k) H[k] = 0.0;
  for (int k = 0; k < 6; ++k) b[k] = 0.0;
  double cost = 0.0;
  bool valid = true;
  const double f = cam.f;
  for (const StereoPoint* point : s) {
    const Projected q = project(*point, cam, T);
    valid = valid && q.in_front;
    const double* p = q.p;
    const double xl = q.xl, xr = q.xr, yn = q.yn;
    const double r_lu = q.r[0], r_v = q.r[1], r_ru = q.r[2], r_rv = q.r[3];
    cost += ((r_lu * r_lu + r_v * r_v) + r_ru * r_ru) + r_rv * r_rv;
    const double fz = f * q.inv_z;
    const double a_lu[3] = {fz, 0.0, -fz * xl};
    const double a_v[3] = {0.0, fz, -fz * yn};
    const double a_ru[3] = {fz, 0.0, -fz * xr};
    // [a, p × a], the cross product as (p1 a2 - p2 a1, p2 a0 - p0 a2, p0 a1 - p1 a0).
    auto row = [&](const double a[3], double j[6]) {
      j[0] = a[0];
      j[1] = a[1];
      j[2] = a[2];
      j[3] = p[1] * a[2] - p[2] * a[1];
      j[4] = p[2] * a[0] - p[0] * a[2];
      j[5] = p[0] * a[1] - p[1] * a[0];
    };
    double j_lu[6], j_v[6], j_ru[6];
    row(a_lu, j_lu);
    row(a_v, j_v);
    row(a_ru, j_ru);
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) H[up(r, c)] += (j_lu[r] * j_lu[c] + 2.0 * j_v[r] * j_v[c]) + j_ru[r] * j_ru[c];
    }
    const double r_vv = r_v + r_rv;
    for (int r = 0; r < 6; ++r) b[r] += (j_lu[r] * r_lu + j_v[r] * r_vv) + j_ru[r] * r_ru;
  }
  return valid && std::isfinite(cost) ? cost : kInf;
}

// H δ = b by an unpivoted LDLᵀ of the upper triangle; false if the largest diagonal entry is not
// positive and finite, a diagonal entry is NaN, a pivot is not above kRelativePivotTolerance times the
// largest diagonal entry, or δ is not finite.
bool solve_ldlt6(const double H[21], const double b[6], double x[6]) noexcept {
  double h_max = H[up(0, 0)];
  for (int j = 1; j < 6; ++j) h_max = H[up(j, j)] > h_max ? H[up(j, j)] : h_max;
  bool ok = h_max > 0.0 && std::isfinite(h_max);
  for (int j = 0; j < 6; ++j) ok = ok && H[up(j, j)] == H[up(j, j)];
  const double min_pivot = kRelativePivotTolerance * h_max;
  double L[6][6];
  double D[6];
  for (int j = 0; j < 6; ++j) {
    double d = H[up(j, j)];
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    ok = ok && d > min_pivot;
    D[j] = d;
    const double inv_d = 1.0 / d;
    for (int i = j + 1; i < 6; ++i) {
      double v = H[up(j, i)];
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k] * D[k];
      L[i][j] = v * inv_d;
    }
  }
  double y[6];
  for (int i = 0; i < 6; ++i) {
    double v = b[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v;
  }
  for (int i = 0; i < 6; ++i) y[i] /= D[i];
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
    for (int k = i + 1; k < 6; ++k) v -= L[k][i] * x[k];
    x[i] = v;
  }
  for (int i = 0; i < 6; ++i) ok = ok && std::isfinite(x[i]);
  return ok;
}

// T ← exp(δ) T: |ω|² left to right, the series below 1e-8, products as in transform().
Pose apply_update(const double delta[6], const Pose& T) noexcept {
  const double nu[3] = {delta[0], delta[1], delta[2]};
  const double om[3] = {delta[3], delta[4], delta[5]};
  const double theta_sq = (om[0] * om[0] + om[1] * om[1]) + om[2] * om[2];
  const bool small = theta_sq < 1e-8;
  const double theta = std::sqrt(theta_sq);
  const double sn = small ? 0.0 : std::sin(theta);
  const double cs = small ? 0.0 : std::cos(theta);
  const double a = small ? 1.0 - theta_sq / 6.0 : sn / theta;
  const double b = small ? 0.5 - theta_sq / 24.0 : (1.0 - cs) / theta_sq;
  const double c = small ? 1.0 / 6.0 - theta_sq / 120.0 : (theta - sn) / (theta_sq * theta);
  const double W[3][3] = {{0.0, -om[2], om[1]}, {om[2], 0.0, -om[0]}, {-om[1], om[0], 0.0}};
  double dR[3][3], V[3][3];
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) {
      const double id = r == q ? 1.0 : 0.0;
      const double w2 = om[r] * om[q] - theta_sq * id;
      dR[r][q] = (id + a * W[r][q]) + b * w2;
      V[r][q] = (id + b * W[r][q]) + c * w2;
    }
  }
  Pose out;
  for (int q = 0; q < 3; ++q) {
    for (int r = 0; r < 2; ++r) out.R[r][q] = (dR[r][0] * T.R[0][q] + dR[r][1] * T.R[1][q]) + dR[r][2] * T.R[2][q];
    out.R[2][q] = dR[2][0] * T.R[0][q] + (dR[2][1] * T.R[1][q] + dR[2][2] * T.R[2][q]);
  }
  for (int r = 0; r < 2; ++r) {
    out.t[r] = ((dR[r][0] * T.t[0] + dR[r][1] * T.t[1]) + dR[r][2] * T.t[2]) +
               ((V[r][0] * nu[0] + V[r][1] * nu[1]) + V[r][2] * nu[2]);
  }
  out.t[2] = (dR[2][0] * T.t[0] + (dR[2][1] * T.t[1] + dR[2][2] * T.t[2])) +
             (V[2][0] * nu[0] + (V[2][1] * nu[1] + V[2][2] * nu[2]));
  return out;
}

// Σ |r|², each as (r0² + r2²) + (r1² + r3²); +inf where a point cannot be projected or not finite.
double cost_at(const std::array<const StereoPoint*, 3>& s, const RectifiedStereoCamera& cam, const Pose& T) noexcept {
  double cost = 0.0;
  bool valid = true;
  for (const StereoPoint* point : s) {
    const Projected q = project(*point, cam, T);
    valid = valid && q.in_front;
    const double* r = q.r;
    cost += (r[0] * r[0] + r[2] * r[2]) + (r[1] * r[1] + r[3] * r[3]);
  }
  return valid && std::isfinite(cost) ? cost : kInf;
}

// One sample: Gauss-Newton from `prior` (cost and normal equations there), each step taken if it does
// not raise the cost; converged on a step below convergence_step, stalled on a rejected step.
SolverResult solve_one(const std::array<const StereoPoint*, 3>& s, const RectifiedStereoCamera& cam, const SE3& T_init,
                       const Pose& prior, int max_iterations, double convergence_step) noexcept {
  SolverResult res;
  res.T_cur_prev = T_init;
  double H[21], b[6];
  const double cost_init = accumulate(s, cam, prior, H, b);
  res.cost = cost_init;
  if (!std::isfinite(cost_init)) return res;
  Pose T = prior;
  double cost = cost_init;
  int iterations = 0;
  SolverStatus status = SolverStatus::MaxIterations;
  while (iterations < max_iterations) {
    double delta[6];
    if (!solve_ldlt6(H, b, delta)) return res;
    const double norm_sq = (delta[0] * delta[0] + (delta[2] * delta[2] + delta[4] * delta[4])) +
                           (delta[1] * delta[1] + (delta[3] * delta[3] + delta[5] * delta[5]));
    ++iterations;
    const Pose T_new = apply_update(delta, T);
    if (std::sqrt(norm_sq) < convergence_step) {
      const double cost_new = cost_at(s, cam, T_new);
      if (cost_new <= cost) {
        T = T_new;
        cost = cost_new;
      }
      status = SolverStatus::Converged;
      break;
    }
    double H_new[21], b_new[6];
    const double cost_new = accumulate(s, cam, T_new, H_new, b_new);
    if (!(cost_new <= cost)) {
      status = SolverStatus::Stalled;
      break;
    }
    T = T_new;
    cost = cost_new;
    for (int e = 0; e < 21; ++e) H[e] = H_new[e];
    for (int e = 0; e < 6; ++e) b[e] = b_new[e];
  }
  Mat3 R;
  Vec3 t;
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) R(r, q) = T.R[r][q];
    t(r) = T.t[r];
  }
  if (!(R.allFinite() && t.allFinite())) return res;
  res.status = status;
  res.T_cur_prev = SE3(nearest_so3(R), t);
  res.cost = cost;
  res.iterations = static_cast<std::uint32_t>(iterations);
  return res;
}

}  // namespace

void solve_pose3_scalar(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                        const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept {
  const bool init_finite = T_init.translation().allFinite() && T_init.so3().quaternion().coeffs().allFinite();
  if (!init_finite) {
    for (std::size_t j = 0; j < samples.size(); ++j) out[j] = SolverResult{};
    return;
  }
  Pose prior;
  const Mat3 R0 = T_init.rotation_matrix();
  for (int r = 0; r < 3; ++r) {
    for (int q = 0; q < 3; ++q) prior.R[r][q] = R0(r, q);
    prior.t[r] = T_init.translation()(r);
  }
  for (std::size_t j = 0; j < samples.size(); ++j) {
    out[j] = solve_one(samples[j], camera, T_init, prior, max_iterations, convergence_step);
  }
}

}  // namespace esvo::estimation
