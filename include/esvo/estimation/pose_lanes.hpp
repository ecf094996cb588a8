#pragma once
// The per-point sums of the Gauss-Newton solvers (pose_solver.cpp), 8 points per vector lane group (at
// active_isa()): each lane computes one point's terms with the IEEE operations of the plain C++ twins
// below, in their order, and the terms are summed point by point in input order, so every result is
// bit-identical to the twin's (tested).

#include <span>
#include <vector>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

// Σ |r_i|² (r_i as in stereo_residual, each |r|² summed as r0² + r1² + r2² + r3²) and the normal
// equations' upper triangle of H (lower part zero) and b = -Σ Jᵀ r; +inf (H, b unspecified) if a
// point is not in front of the camera or the cost is not finite.
[[nodiscard]] double accumulate_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                      const Mat3& R, const Vec3& t, Mat6* H, Vec6* b) noexcept;

// Σ |r_i|² (r_i as in stereo_residual); +inf as above.
[[nodiscard]] double cost_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                                const Vec3& t) noexcept;

// The joint problem's cost Σ |obs_prev_i - π(X_i)|² + |obs_cur_i - π(R X_i + t)|²; +inf as above.
[[nodiscard]] double joint_cost_lanes(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                      const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept;

// The plain C++ twins of the three (pose_sums.cpp; the kernels must equal them bit for bit, Isa::Scalar
// runs them): point by point, p = R X + t with rows 0 and 1 summed left to right and row 2 as
// a0 + (a1 + a2), H's terms as (lu + 2 v) + ru, |r|² as (r0² + r2²) + (r1² + r3²) in the costs.
[[nodiscard]] double accumulate_scalar(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                       const Mat3& R, const Vec3& t, Mat6* H, Vec6* b) noexcept;
[[nodiscard]] double cost_scalar(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                 const Mat3& R, const Vec3& t) noexcept;
[[nodiscard]] double joint_cost_scalar(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                       const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept;

}  // namespace esvo::estimation
