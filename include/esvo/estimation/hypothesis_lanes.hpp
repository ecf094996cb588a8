#pragma once
// The RANSAC hypotheses, several at a time: solve_pose on 3-point samples without step halving
// (max_step_halvings = 0), one sample per vector lane (AVX-512 or AVX2 when the CPU has it, else the
// baseline ISA). Every lane performs exactly the IEEE operations of the scalar solve_pose, in the
// same order (Eigen's own evaluation order of the products it uses included), so each result is
// bit-identical to solve_pose's on that sample: status, pose, cost and iterations (tested).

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

// The same, compiled for the baseline ISA only (what runs on CPUs without AVX2), for tests.
void solve_pose3_lanes_baseline(std::span<const std::array<const StereoPoint*, 3>> samples,
                                const RectifiedStereoCamera& camera, const SE3& T_init, int max_iterations,
                                double convergence_step, SolverResult* out) noexcept;

}  // namespace esvo::estimation
