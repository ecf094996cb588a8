#pragma once
// Small dense solves of the Gauss-Newton solvers, written out for speed.

#include "esvo/geometry/se3.hpp"

namespace esvo::estimation {

// The inverse of a symmetric positive-definite 3×3 A (its lower triangle is read) by a diagonally
// pivoted LDLᵀ factorisation, the algorithm of Eigen::LDLT<Mat3>(A).solve(Mat3::Identity()) (pivot on
// the largest remaining diagonal entry, the first one on ties; forward substitution, division by D,
// back substitution). The plain C++ twin of the joint step's lane LDLT (joint_lanes.hpp), which equals
// it bit for bit. Returns false, `inverse` unspecified, unless every pivot D_k > 0 (the condition
// `ldlt.info() == Success && ldlt.vectorD().minCoeff() > 0` for any A without NaN; with a NaN anywhere
// it returns false).
[[nodiscard]] bool ldlt_inverse3(const Mat3& A, Mat3* inverse) noexcept;

// The rotation of a (nearly orthonormal) rotation matrix, through Eigen's quaternion conversion; the
// identity if that is not finite or degenerate (the solvers' matrices drift from orthonormality by
// ~1e-15 per update).
[[nodiscard]] SO3 nearest_so3(const Mat3& R) noexcept;

}  // namespace esvo::estimation
