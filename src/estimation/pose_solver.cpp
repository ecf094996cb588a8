#include "esvo/estimation/pose_solver.hpp"

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "esvo/estimation/joint_lanes.hpp"
#include "esvo/estimation/pose_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Cost at (R, t) and the normal equations there (upper triangle of H only); +inf if a point cannot
// be projected (pose_lanes.hpp: the points' terms in vector lanes, summed in input order).
double accumulate(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                  const Vec3& t, Mat6* H, Vec6* b) noexcept {
  return accumulate_lanes(points, camera, R, t, H, b);
}

// Solves H x = b for a symmetric 6×6 H given by its upper triangle, by an unpivoted LDLᵀ
// factorisation (H is positive semi-definite as a sum of JᵀJ). Fails if a pivot D_j is not above
// rel_tol × max_j H_jj: H is singular (rank-deficient geometry) or not finite.
bool solve_ldlt6(const Mat6& H, const Vec6& b, double rel_tol, Vec6* x) noexcept {
  double L[6][6];
  double D[6];
  const double h_max = H.diagonal().maxCoeff();
  if (!(h_max > 0.0) || !std::isfinite(h_max)) return false;
  const double min_pivot = rel_tol * h_max;
  for (int j = 0; j < 6; ++j) {
    double d = H(j, j);
    for (int k = 0; k < j; ++k) d -= L[j][k] * L[j][k] * D[k];
    if (!(d > min_pivot)) return false;
    D[j] = d;
    const double inv_d = 1.0 / d;
    for (int i = j + 1; i < 6; ++i) {
      double v = H(j, i);
      for (int k = 0; k < j; ++k) v -= L[i][k] * L[j][k] * D[k];
      L[i][j] = v * inv_d;
    }
  }
  double y[6];
  for (int i = 0; i < 6; ++i) {
    double v = b(i);
    for (int k = 0; k < i; ++k) v -= L[i][k] * y[k];
    y[i] = v;
  }
  for (int i = 0; i < 6; ++i) y[i] /= D[i];
  for (int i = 5; i >= 0; --i) {
    double v = y[i];
    for (int k = i + 1; k < 6; ++k) v -= L[k][i] * (*x)(k);
    (*x)(i) = v;
  }
  return x->allFinite();
}

// T ← exp(δ) T on a rotation-matrix representation, with one sincos: the same maths as
// SE3::exp (Rodrigues, translation V(ω) ν with V the left Jacobian), without quaternion round trips.
void apply_update(const Vec6& delta, const Mat3& R, const Vec3& t, Mat3* R_out, Vec3* t_out) noexcept {
  const Vec3 nu = delta.head<3>();
  const Vec3 omega = delta.tail<3>();
  const double theta_sq = omega.squaredNorm();
  double a = 0.0;  // sin θ / θ
  double b = 0.0;  // (1 - cos θ) / θ²
  double c = 0.0;  // (θ - sin θ) / θ³
  if (theta_sq < 1e-8) {
    a = 1.0 - theta_sq / 6.0;
    b = 0.5 - theta_sq / 24.0;
    c = 1.0 / 6.0 - theta_sq / 120.0;
  } else {
    const double theta = std::sqrt(theta_sq);
    const double sn = std::sin(theta);
    const double cs = std::cos(theta);
    a = sn / theta;
    b = (1.0 - cs) / theta_sq;
    c = (theta - sn) / (theta_sq * theta);
  }
  const Mat3 W = hat(omega);
  const Mat3 W2 = omega * omega.transpose() - theta_sq * Mat3::Identity();  // hat(ω)²
  const Mat3 dR = Mat3::Identity() + a * W + b * W2;
  const Mat3 V = Mat3::Identity() + b * W + c * W2;
  *R_out = dR * R;
  *t_out = dR * t + V * nu;
}

bool is_finite(const SE3& T) noexcept {
  return T.translation().allFinite() && T.so3().quaternion().coeffs().allFinite();
}

double cost_at(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
               const Vec3& t) noexcept {
  return cost_lanes(points, camera, R, t);
}

}  // namespace

double normal_equations(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const SE3& T_cur_prev,
                        Mat6* H, Vec6* b) noexcept {
  const double cost = accumulate(points, camera, T_cur_prev.rotation_matrix(), T_cur_prev.translation(), H, b);
  H->triangularView<Eigen::StrictlyLower>() = H->transpose();
  return cost;
}

double reprojection_cost(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                         const SE3& T_cur_prev) noexcept {
  return cost_at(points, camera, T_cur_prev.rotation_matrix(), T_cur_prev.translation());
}

SolverResult solve_pose(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const SE3& T_init,
                        int max_iterations, double convergence_step, int max_step_halvings) noexcept {
  SolverResult result;
  result.T_cur_prev = is_finite(T_init) ? T_init : SE3();
  if (points.size() < 3 || !is_finite(T_init)) return result;

  Mat3 R = T_init.rotation_matrix();
  Vec3 t = T_init.translation();
  Mat6 H;
  Vec6 b;
  double cost = accumulate(points, camera, R, t, &H, &b);
  result.cost = cost;
  if (!std::isfinite(cost)) return result;

  Mat6 H_new;
  Vec6 b_new;
  Mat3 R_new;
  Vec3 t_new;
  SolverStatus status = SolverStatus::MaxIterations;
  std::uint32_t iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    Vec6 delta;
    if (!solve_ldlt6(H, b, kRelativePivotTolerance, &delta)) return result;
    const bool small = delta.norm() < convergence_step;
    ++iterations;

    bool accepted = false;
    if (small) {
      // Converged: apply the last step if it does not hurt; no Jacobians needed any more.
      apply_update(delta, R, t, &R_new, &t_new);
      const double cost_new = cost_at(points, camera, R_new, t_new);
      if (cost_new <= cost) {
        R = R_new;
        t = t_new;
        cost = cost_new;
      }
      status = SolverStatus::Converged;
      break;
    }
    for (int h = 0; h <= max_step_halvings; ++h) {
      apply_update(delta, R, t, &R_new, &t_new);
      const double cost_new = accumulate(points, camera, R_new, t_new, &H_new, &b_new);
      if (cost_new <= cost) {
        accepted = true;
        R = R_new;
        t = t_new;
        cost = cost_new;
        H = H_new;
        b = b_new;
        break;
      }
      delta *= 0.5;
    }
    if (!accepted) {
      status = SolverStatus::Stalled;
      break;
    }
  }
  if (!R.allFinite() || !t.allFinite()) return result;
  result.status = status;
  result.T_cur_prev = SE3(nearest_so3(R), t);
  result.cost = cost;
  result.iterations = iterations;
  return result;
}

namespace {

// Cost of the joint problem at (R, t, X); +inf if a point cannot be projected in either frame.
double joint_cost(std::span<const StereoPoint> points, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                  const Mat3& R, const Vec3& t) noexcept {
  return joint_cost_lanes(points, X, camera, R, t);
}

// The Gauss-Newton step of the joint problem: δ (motion) and ΔX_i, by the Schur complement
// (joint_lanes.hpp: the per-point blocks in vector lanes, the reduced 6×6 system solved here).
bool joint_step(std::span<const StereoPoint> points, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                const Mat3& R, const Vec3& t, JointBlocks* ws, Vec6* delta, std::vector<Vec3>* dX) {
  Mat6 S;
  Vec6 g;
  if (!joint_reduced_system(points, X, camera, R, t, ws, &S, &g)) return false;
  if (!solve_ldlt6(S, g, kRelativePivotTolerance, delta)) return false;
  joint_back_substitute(*ws, *delta, dX);
  return true;
}

}  // namespace

SolverResult refine_joint(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const SE3& T_init,
                          int max_iterations, double convergence_step, std::vector<Vec3>* X_out,
                          int max_step_halvings) {
  SolverResult result;
  result.T_cur_prev = is_finite(T_init) ? T_init : SE3();
  std::vector<Vec3> X(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) X[i] = points[i].X_prev;
  if (X_out != nullptr) *X_out = X;
  if (points.size() < 3 || !is_finite(T_init)) return result;

  Mat3 R = T_init.rotation_matrix();
  Vec3 t = T_init.translation();
  double cost = joint_cost(points, X, camera, R, t);
  result.cost = cost;
  if (!std::isfinite(cost)) return result;

  JointBlocks ws;
  std::vector<Vec3> dX;
  std::vector<Vec3> X_new(points.size());
  Mat3 R_new;
  Vec3 t_new;
  SolverStatus status = SolverStatus::MaxIterations;
  std::uint32_t iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    Vec6 delta;
    if (!joint_step(points, X, camera, R, t, &ws, &delta, &dX)) return result;
    ++iterations;
    const bool small = delta.norm() < convergence_step;
    bool accepted = false;
    double scale = 1.0;
    for (int h = 0; h <= max_step_halvings; ++h) {
      apply_update(scale * delta, R, t, &R_new, &t_new);
      for (std::size_t i = 0; i < X.size(); ++i) X_new[i] = X[i] + scale * dX[i];
      const double cost_new = joint_cost(points, X_new, camera, R_new, t_new);
      if (cost_new <= cost) {
        accepted = true;
        R = R_new;
        t = t_new;
        X.swap(X_new);
        cost = cost_new;
        break;
      }
      scale *= 0.5;
    }
    if (small) {
      status = SolverStatus::Converged;
      break;
    }
    if (!accepted) {
      status = SolverStatus::Stalled;
      break;
    }
  }
  if (!R.allFinite() || !t.allFinite()) return result;
  result.status = status;
  result.T_cur_prev = SE3(nearest_so3(R), t);
  result.cost = cost;
  result.iterations = iterations;
  if (X_out != nullptr) *X_out = std::move(X);
  return result;
}

}  // namespace esvo::estimation
