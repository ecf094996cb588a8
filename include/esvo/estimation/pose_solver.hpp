#pragma once
// Gauss-Newton on SE(3) for the stereo reprojection cost  C(T) = Σ_i |r_i(T)|²  (stereo_reprojection.hpp).
//
// Each iteration builds the 6×6 normal equations H = Σ JᵀJ, g = Σ Jᵀr, solves H δ = -g by an
// unpivoted LDLᵀ factorisation and updates T ← exp(δ) · T. A step that does not decrease the cost
// (or moves a point behind the camera) is halved up to `max_step_halvings` times; if none helps, the
// solver stops at the best pose so far (Stalled, a valid result). It stops with Converged when
// |δ| < convergence_step (that last step is applied if it does not increase the cost).
// H is singular (Failed) when a pivot of its LDLᵀ is not above kRelativePivotTolerance × its largest
// diagonal entry: collinear points, fewer than 3 points. No allocation: fixed-size Eigen types only.

#include <cstdint>
#include <span>
#include <vector>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

enum class SolverStatus : std::uint8_t { Converged, MaxIterations, Stalled, Failed };

struct SolverResult {
  SolverStatus status = SolverStatus::Failed;
  SE3 T_cur_prev;     // the input pose when status == Failed; always finite
  double cost = 0.0;  // Σ |r_i|² at T_cur_prev [px²]
  std::uint32_t iterations = 0;
  [[nodiscard]] bool ok() const noexcept { return status != SolverStatus::Failed; }
};

inline constexpr int kMaxStepHalvings = 4;
inline constexpr double kRelativePivotTolerance = 1e-12;

// Minimises the stereo reprojection cost of `points` starting from `T_init`. RANSAC hypotheses use
// max_step_halvings = 0 (libviso2 has no line search; a diverging 3-point sample then stops at once).
[[nodiscard]] SolverResult solve_pose(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                      const SE3& T_init, int max_iterations, double convergence_step,
                                      int max_step_halvings = kMaxStepHalvings) noexcept;

// The normal equations at T: H = Σ JᵀJ (symmetric), b = -Σ Jᵀ r, so that the Gauss-Newton step
// solves H δ = b; returns the cost Σ |r_i|², +inf if a point lands behind the camera (H, b then
// unspecified). The solver's own (specialised) accumulation, exposed for tests and diagnostics.
[[nodiscard]] double normal_equations(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                      const SE3& T_cur_prev, Mat6* H, Vec6* b) noexcept;

// Two-view stereo bundle adjustment: minimises over T and the points X_i
//   Σ_i |obs_prev_i - π(X_i)|² + |obs_cur_i - π(T X_i)|²     (π = both rectified views, 4 residuals)
// from `T_init` and the points' X_prev, by Gauss-Newton with the points eliminated per iteration
// (Schur complement: one 3×3 block per point, then the 6×6 reduced system). Same step control as
// solve_pose (halving, Stalled, Converged on |δ| of the motion). `X_out` (optional) receives the
// refined points. `cost` is the full cost above; Failed if the reduced system is singular.
[[nodiscard]] SolverResult refine_joint(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                        const SE3& T_init, int max_iterations, double convergence_step,
                                        std::vector<Vec3>* X_out = nullptr, int max_step_halvings = kMaxStepHalvings);

// Σ |r_i|² of `points` under T; +inf if a point lands behind the camera.
[[nodiscard]] double reprojection_cost(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                       const SE3& T_cur_prev) noexcept;

}  // namespace esvo::estimation
