#include "esvo/geometry/se3.hpp"

#include <cmath>

#include "esvo/common/check.hpp"

namespace esvo {
namespace {

constexpr double kSmallAngle = 1e-8;

}  // namespace

Mat3 hat(const Vec3& v) noexcept {
  Mat3 m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Vec3 vee(const Mat3& m) noexcept { return {m(2, 1), m(0, 2), m(1, 0)}; }

SO3::SO3(const Eigen::Quaterniond& q) : q_(q) {
  const double n = q.norm();
  ESVO_CHECK(std::isfinite(n) && n > 1e-12) << "quaternion must be finite and non-zero";
  q_.coeffs() /= n;
}

SO3 SO3::from_matrix(const Mat3& R, double tol) {
  ESVO_CHECK(R.allFinite()) << "rotation matrix has non-finite entries";
  const double ortho_err = (R * R.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
  ESVO_CHECK(ortho_err <= tol && R.determinant() > 0.0)
      << "matrix is not a rotation (|R Rᵀ - I|max = " << ortho_err << ", det = " << R.determinant() << ")";
  return SO3(Eigen::Quaterniond(R));
}

SO3 SO3::exp(const Vec3& omega) noexcept {
  const double theta_sq = omega.squaredNorm();
  const double theta = std::sqrt(theta_sq);
  double real = 0.0;
  double imag_factor = 0.0;
  if (theta < kSmallAngle) {
    // Taylor expansion: cos(θ/2) ≈ 1 - θ²/8, sin(θ/2)/θ ≈ 1/2 - θ²/48.
    real = 1.0 - theta_sq / 8.0;
    imag_factor = 0.5 - theta_sq / 48.0;
  } else {
    real = std::cos(0.5 * theta);
    imag_factor = std::sin(0.5 * theta) / theta;
  }
  Eigen::Quaterniond q(real, imag_factor * omega.x(), imag_factor * omega.y(), imag_factor * omega.z());
  q.normalize();
  return SO3(q, Unchecked{});
}

Vec3 SO3::log() const noexcept {
  // Work with w >= 0 so the returned angle is in [0, π].
  Eigen::Quaterniond q = q_;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double sin_half = v.norm();
  const double w = q.w();
  if (sin_half < kSmallAngle) {
    // θ ≈ 2 sin(θ/2) / cos(θ/2) for small angles; 2/w (1 - sin²/(3w²)).
    return (2.0 / w - (2.0 / 3.0) * sin_half * sin_half / (w * w * w)) * v;
  }
  // atan2 is accurate over the whole range, including θ near π where w → 0.
  const double theta = 2.0 * std::atan2(sin_half, w);
  return (theta / sin_half) * v;
}

SO3 SO3::operator*(const SO3& other) const noexcept {
  Eigen::Quaterniond q = q_ * other.q_;
  q.normalize();
  return SO3(q, Unchecked{});
}

Mat3 SO3::left_jacobian(const Vec3& omega) noexcept {
  const double theta = omega.norm();
  const Mat3 W = hat(omega);
  if (theta < 1e-5) return Mat3::Identity() + 0.5 * W + W * W / 6.0;
  const double t2 = theta * theta;
  return Mat3::Identity() + (1.0 - std::cos(theta)) / t2 * W + (theta - std::sin(theta)) / (t2 * theta) * W * W;
}

Mat3 SO3::left_jacobian_inverse(const Vec3& omega) noexcept {
  const double theta = omega.norm();
  const Mat3 W = hat(omega);
  if (theta < 1e-5) return Mat3::Identity() - 0.5 * W + W * W / 12.0;
  const double half = 0.5 * theta;
  const double cot_half = std::cos(half) / std::sin(half);
  return Mat3::Identity() - 0.5 * W + (1.0 - half * cot_half) / (theta * theta) * W * W;
}

SE3 SE3::from_matrix(const Mat4& T, double tol) {
  ESVO_CHECK(T.allFinite()) << "pose matrix has non-finite entries";
  ESVO_CHECK(std::abs(T(3, 0)) <= tol && std::abs(T(3, 1)) <= tol && std::abs(T(3, 2)) <= tol &&
             std::abs(T(3, 3) - 1.0) <= tol)
      << "last row of a pose matrix must be [0 0 0 1]";
  return {SO3::from_matrix(T.topLeftCorner<3, 3>(), tol), T.topRightCorner<3, 1>()};
}

SE3 SE3::exp(const Vec6& xi) noexcept {
  const Vec3 nu = xi.head<3>();
  const Vec3 omega = xi.tail<3>();
  return {SO3::exp(omega), SO3::left_jacobian(omega) * nu};
}

Vec6 SE3::log() const noexcept {
  const Vec3 omega = R_.log();
  Vec6 xi;
  xi.head<3>() = SO3::left_jacobian_inverse(omega) * t_;
  xi.tail<3>() = omega;
  return xi;
}

SE3 SE3::inverse() const noexcept {
  const SO3 R_inv = R_.inverse();
  return {R_inv, -(R_inv * t_)};
}

Mat4 SE3::matrix() const noexcept {
  Mat4 T = Mat4::Identity();
  T.topLeftCorner<3, 3>() = R_.matrix();
  T.topRightCorner<3, 1>() = t_;
  return T;
}

Mat6 SE3::adjoint() const noexcept {
  const Mat3 R = R_.matrix();
  Mat6 A = Mat6::Zero();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = hat(t_) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

SE3 interpolate(const SE3& a, const SE3& b, double s) noexcept {
  const SO3 dR = a.so3().inverse() * b.so3();
  const SO3 R = a.so3() * SO3::exp(s * dR.log());
  return {R, (1.0 - s) * a.translation() + s * b.translation()};
}

}  // namespace esvo
