#pragma once
// The RANSAC hypotheses, several at a time: solve_pose on 3-point samples without step halving
// (max_step_halvings = 0), one sample per vector lane (at active_isa()). Every lane performs exactly the
// IEEE operations of the plain C++ twin solve_pose3_scalar, in its order, so each result is
// bit-identical to the twin's on that sample: status, pose, cost and iterations (tested).

#include <array>
#include <span>

#include "esvo/estimation/pose_solver.hpp"

namespace esvo::estimation {

inline constexpr std::size_t kHypothesisLanes = 8;

// out[k] = solve_pose({*samples[k][0], *samples[k][1], *samples[k][2]}, camera, T_init, max_iterations,
// convergence_step, 0) for every k < samples.size(). The samples stream through kHypothesisLanes
// lanes: a lane whose solve has ended takes the next sample, so no lane idles while others iterate.
void solve_pose3_lanes(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                       const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept;

// The plain C++ twin (hypothesis_solve.cpp; the kernel must equal it bit for bit, Isa::Scalar runs it):
// one sample after the other.
void solve_pose3_scalar(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                        const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept;

}  // namespace esvo::estimation
