#include "esvo/estimation/pose_solver.hpp"

#include <cmath>
#include <limits>

#include <Eigen/Cholesky>

namespace esvo::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Cost at (R, t) and the normal equations there; +inf if a point cannot be projected.
double accumulate(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                  const Vec3& t, Mat6* H, Vec6* g) noexcept {
  H->setZero();
  g->setZero();
  double cost = 0.0;
  Vec4 r;
  Mat46 J;
  for (const StereoPoint& point : points) {
    if (!stereo_residual(camera, R, t, point, &r, &J)) return kInf;
    H->noalias() += J.transpose() * J;
    g->noalias() += J.transpose() * r;
    cost += r.squaredNorm();
  }
  return std::isfinite(cost) ? cost : kInf;
}

bool is_finite(const SE3& T) noexcept {
  return T.translation().allFinite() && T.so3().quaternion().coeffs().allFinite();
}

}  // namespace

double reprojection_cost(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                         const SE3& T_cur_prev) noexcept {
  const Mat3 R = T_cur_prev.rotation_matrix();
  const Vec3& t = T_cur_prev.translation();
  double cost = 0.0;
  Vec4 r;
  for (const StereoPoint& point : points) {
    if (!stereo_residual(camera, R, t, point, &r)) return kInf;
    cost += r.squaredNorm();
  }
  return std::isfinite(cost) ? cost : kInf;
}

SolverResult solve_pose(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const SE3& T_init,
                        int max_iterations, double convergence_step) noexcept {
  SolverResult result;
  result.T_cur_prev = is_finite(T_init) ? T_init : SE3();
  if (points.size() < 3 || !is_finite(T_init)) return result;

  SE3 T = T_init;
  Mat6 H;
  Vec6 g;
  double cost = accumulate(points, camera, T.rotation_matrix(), T.translation(), &H, &g);
  result.cost = cost;
  if (!std::isfinite(cost)) return result;

  Mat6 H_new;
  Vec6 g_new;
  Eigen::LDLT<Mat6> ldlt;
  SolverStatus status = SolverStatus::MaxIterations;
  std::uint32_t iterations = 0;
  for (int it = 0; it < max_iterations; ++it) {
    ldlt.compute(H);
    if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return result;
    const Vec6 D = ldlt.vectorD();
    const double d_max = D.maxCoeff();
    if (!(d_max > 0.0) || !(D.minCoeff() > kRelativePivotTolerance * d_max)) return result;
    Vec6 delta = ldlt.solve(-g);
    if (!delta.allFinite()) return result;
    const bool small = delta.norm() < convergence_step;
    ++iterations;

    bool accepted = false;
    SE3 T_new;
    double cost_new = kInf;
    for (int h = 0; h <= kMaxStepHalvings; ++h) {
      T_new = SE3::exp(delta) * T;
      cost_new = accumulate(points, camera, T_new.rotation_matrix(), T_new.translation(), &H_new, &g_new);
      if (cost_new <= cost) {
        accepted = true;
        break;
      }
      if (small) break;  // a sub-tolerance step that does not help: we are at the minimum
      delta *= 0.5;
    }
    if (accepted) {
      T = T_new;
      cost = cost_new;
      H = H_new;
      g = g_new;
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
  result.status = status;
  result.T_cur_prev = T;
  result.cost = cost;
  result.iterations = iterations;
  return result;
}

}  // namespace esvo::estimation
