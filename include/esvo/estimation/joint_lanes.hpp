#pragma once
// The Gauss-Newton step of the joint (two-view bundle adjustment) refinement, 8 points per vector
// lane group (at active_isa()): per point the 4×6 motion and 4×3 point Jacobians, the 3×3 point
// block H_XX (inverted by ldlt_inverse3), H_δX and b_X; the reduced 6×6 system
// S = Σ (J_δᵀJ_δ - H_δX H_XX⁻¹ H_δXᵀ), g = Σ (J_δᵀ r - H_δX H_XX⁻¹ b_X) summed point by point in input
// order; and the back substitution ΔX_i = H_XX⁻¹ (b_X - H_δXᵀ δ). Every lane performs the IEEE
// operations of the plain C++ twins (joint_step.cpp) in their order, so S, g and ΔX are bit-identical
// to theirs (tested).

#include <span>
#include <vector>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

// Per-point blocks of one step, kept for the back substitution (a reused buffer).
struct JointBlocks {
  std::vector<double> data;  // per group of 8 points: H_XX⁻¹ (9), H_δX (18), b_X (3) lanes
  std::size_t points = 0;
};

// S (upper triangle and diagonal only; the strictly lower part is left zero) and g of the reduced
// system at (R, t, X); false if a point cannot be projected in either frame or its H_XX has a pivot
// that is not positive.
[[nodiscard]] bool joint_reduced_system(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                        const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                                        JointBlocks* blocks, Mat6* S, Vec6* g) noexcept;
// The plain C++ twin (joint_step.cpp; the kernels must equal it bit for bit, Isa::Scalar runs it).
[[nodiscard]] bool joint_reduced_system_scalar(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                               const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                                               JointBlocks* blocks, Mat6* S, Vec6* g) noexcept;

// ldlt_inverse3 (small_solve.hpp, its plain C++ twin) on up to 8 matrices at once, as the joint step
// runs it (for tests): inverse[k] and ok[k] for k < A.size() <= 8; inverse[k] is bit-identical to
// ldlt_inverse3's wherever ok[k] (every pivot positive).
void ldlt_inverse3_lanes(std::span<const Mat3> A, Mat3* inverse, bool* ok) noexcept;

// ΔX_i of the motion step δ from the blocks of the last joint_reduced_system (dX resized).
void joint_back_substitute(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX);
void joint_back_substitute_scalar(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX);

}  // namespace esvo::estimation
