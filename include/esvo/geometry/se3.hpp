#pragma once
// Minimal SO(3) / SE(3) Lie groups in double precision, Sophus conventions.
//
// Naming: T_a_b maps points from frame b into frame a:  p_a = T_a_b * p_b,  T_a_c = T_a_b * T_b_c
// (the inner indices cancel). R_a_b and t_a_b are its rotation and translation.
//
//        T_world_cam            T_cam_right
//   world <---------- cam (left) <---------- right
//
// Tangent vectors are ordered (translation ν, rotation ω) for SE(3), as in Sophus:
//   exp([ν; ω]) = [ exp(ω^)  V(ω) ν ; 0 1 ],  V(ω) = I + (1-cos θ)/θ² ω^ + (θ-sin θ)/θ³ ω^².
// Perturbations in the estimation module are left-multiplicative: T ← exp(δ) · T.

#include <Eigen/Geometry>

#include "esvo/geometry/types.hpp"

namespace esvo {

// Skew-symmetric matrix: hat(a) * b == a.cross(b).
[[nodiscard]] Mat3 hat(const Vec3& v) noexcept;
[[nodiscard]] Vec3 vee(const Mat3& m) noexcept;

class SO3 {
 public:
  SO3() noexcept : q_(Eigen::Quaterniond::Identity()) {}
  // Normalises `q`; throws esvo::Error if it is zero or not finite.
  explicit SO3(const Eigen::Quaterniond& q);
  // Projects a (nearly) orthonormal matrix; throws esvo::Error if it is not a rotation within `tol`.
  [[nodiscard]] static SO3 from_matrix(const Mat3& R, double tol = 1e-6);

  [[nodiscard]] static SO3 exp(const Vec3& omega) noexcept;
  // Rotation vector with angle in [0, π].
  [[nodiscard]] Vec3 log() const noexcept;

  [[nodiscard]] SO3 inverse() const noexcept { return SO3(q_.conjugate(), Unchecked{}); }
  [[nodiscard]] SO3 operator*(const SO3& other) const noexcept;
  [[nodiscard]] Vec3 operator*(const Vec3& p) const noexcept { return q_ * p; }
  [[nodiscard]] Mat3 matrix() const noexcept { return q_.toRotationMatrix(); }
  [[nodiscard]] const Eigen::Quaterniond& quaternion() const noexcept { return q_; }
  // Rotation angle in [0, π].
  [[nodiscard]] double angle() const noexcept { return log().norm(); }

  // Left Jacobian of SO(3) and its inverse.
  [[nodiscard]] static Mat3 left_jacobian(const Vec3& omega) noexcept;
  [[nodiscard]] static Mat3 left_jacobian_inverse(const Vec3& omega) noexcept;

 private:
  struct Unchecked {};
  SO3(const Eigen::Quaterniond& q, Unchecked) noexcept : q_(q) {}
  Eigen::Quaterniond q_;
};

class SE3 {
 public:
  SE3() noexcept : t_(Vec3::Zero()) {}
  SE3(const SO3& R, const Vec3& t) noexcept : R_(R), t_(t) {}
  // From a 4x4 homogeneous matrix; throws esvo::Error if the rotation block is not orthonormal within
  // `tol` or the last row is not [0 0 0 1].
  [[nodiscard]] static SE3 from_matrix(const Mat4& T, double tol = 1e-6);

  // Tangent order (ν, ω): translation first.
  [[nodiscard]] static SE3 exp(const Vec6& xi) noexcept;
  [[nodiscard]] Vec6 log() const noexcept;

  [[nodiscard]] SE3 inverse() const noexcept;
  [[nodiscard]] SE3 operator*(const SE3& other) const noexcept { return {R_ * other.R_, R_ * other.t_ + t_}; }
  [[nodiscard]] Vec3 operator*(const Vec3& p) const noexcept { return R_ * p + t_; }
  [[nodiscard]] Mat4 matrix() const noexcept;
  // 6x6 adjoint in (ν, ω) order: exp(Ad_T ξ) = T exp(ξ) T⁻¹.
  [[nodiscard]] Mat6 adjoint() const noexcept;

  [[nodiscard]] const SO3& so3() const noexcept { return R_; }
  [[nodiscard]] Mat3 rotation_matrix() const noexcept { return R_.matrix(); }
  [[nodiscard]] const Vec3& translation() const noexcept { return t_; }
  [[nodiscard]] Vec3& translation() noexcept { return t_; }

 private:
  SO3 R_;
  Vec3 t_;
};

// Interpolates between two poses at fraction s in [0, 1] (geodesic on SO(3), linear on translation).
[[nodiscard]] SE3 interpolate(const SE3& a, const SE3& b, double s) noexcept;

}  // namespace esvo
