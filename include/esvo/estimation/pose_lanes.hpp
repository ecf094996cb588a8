#pragma once
// The per-point sums of the Gauss-Newton solvers (pose_solver.cpp), 8 points per vector lane group
// (AVX-512 or AVX2 when the CPU has it, else the baseline ISA): each lane computes one point's terms with the
// IEEE operations of the scalar code (Eigen's evaluation order included), and the terms are summed
// point by point in input order, so every result is bit-identical to the scalar loop (tested).

#include <span>
#include <vector>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

// Σ |r_i|² (r_i as in stereo_residual, each |r|² summed as r0² + r1² + r2² + r3²) and the normal
// equations' upper triangle of H (lower part zero) and b = -Σ Jᵀ r; +inf (H, b unspecified) if a
// point is not in front of the camera or the cost is not finite.
[[nodiscard]] double accumulate_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                      const Mat3& R, const Vec3& t, Mat6* H, Vec6* b) noexcept;

// Σ stereo_residual(...).squaredNorm() (Eigen's Vec4 order); +inf as above.
[[nodiscard]] double cost_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                const Mat3& R, const Vec3& t) noexcept;

// The joint problem's cost Σ |obs_prev_i - π(X_i)|² + |obs_cur_i - π(R X_i + t)|²; +inf as above.
[[nodiscard]] double joint_cost_lanes(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                      const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept;

// The same three compiled for the baseline ISA only (what runs on CPUs without AVX2), for tests.
[[nodiscard]] double accumulate_lanes_baseline(std::span<const StereoPoint> points,
                                               const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                                               Mat6* H, Vec6* b) noexcept;
[[nodiscard]] double cost_lanes_baseline(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                         const Mat3& R, const Vec3& t) noexcept;
[[nodiscard]] double joint_cost_lanes_baseline(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                               const RectifiedStereoCamera& camera, const Mat3& R,
                                               const Vec3& t) noexcept;

}  // namespace esvo::estimation
