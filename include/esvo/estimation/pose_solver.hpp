#pragma once
// Gauss-Newton on SE(3) for the stereo reprojection cost  C(T) = Σ_i |r_i(T)|²  (stereo_reprojection.hpp).
//
// Each iteration builds the 6×6 normal equations H = Σ JᵀJ, g = Σ Jᵀr, solves H δ = -g with a
// pivoting LDLT and updates T ← exp(δ) · T. A step that does not decrease the cost (or moves a point
// behind the camera) is halved up to kMaxStepHalvings times; if none helps the solver stops (Stalled,
// a valid result: the cost is at a numerical minimum). It stops with Converged when |δ| <
// convergence_step. H is treated as singular (Failed) when its LDLT is not positive definite or its
// smallest pivot is below kRelativePivotTolerance × the largest one: collinear points, fewer than 3
// points, points at infinity. No allocation: fixed-size Eigen types only.

#include <cstdint>
#include <span>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

enum class SolverStatus : std::uint8_t { Converged, MaxIterations, Stalled, Failed };

struct SolverResult {
  SolverStatus status = SolverStatus::Failed;
  SE3 T_cur_prev;            // the input pose when status == Failed; always finite
  double cost = 0.0;         // Σ |r_i|² at T_cur_prev [px²]
  std::uint32_t iterations = 0;
  [[nodiscard]] bool ok() const noexcept { return status != SolverStatus::Failed; }
};

inline constexpr int kMaxStepHalvings = 4;
inline constexpr double kRelativePivotTolerance = 1e-12;

// Minimises the stereo reprojection cost of `points` starting from `T_init`.
[[nodiscard]] SolverResult solve_pose(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                      const SE3& T_init, int max_iterations, double convergence_step) noexcept;

// Σ |r_i|² of `points` under T; +inf if a point lands behind the camera.
[[nodiscard]] double reprojection_cost(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                       const SE3& T_cur_prev) noexcept;

}  // namespace esvo::estimation
