#include "esvo/geometry/camera.hpp"

#include <Eigen/LU>  // Matrix2d::inverse / determinant in undistort
#include <cmath>

#include "esvo/common/check.hpp"

namespace esvo {

std::string_view distortion_name(DistortionModel m) noexcept {
  switch (m) {
    case DistortionModel::None:
      return "none";
    case DistortionModel::RadTan:
      return "radtan";
    case DistortionModel::Equidistant:
      return "equidistant";
  }
  return "?";
}

Mat3 PinholeIntrinsics::matrix() const noexcept {
  Mat3 K;
  K << fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0;
  return K;
}

CameraModel::CameraModel(SensorSize size, PinholeIntrinsics K, DistortionModel model, std::array<double, 4> coeffs)
    : size_(size), K_(K), model_(model), coeffs_(coeffs) {
  ESVO_CHECK(size.width_px > 0 && size.height_px > 0) << "camera size must be positive";
  ESVO_CHECK(std::isfinite(K.fx) && std::isfinite(K.fy) && K.fx > 0.0 && K.fy > 0.0 && std::isfinite(K.cx) &&
             std::isfinite(K.cy))
      << "camera intrinsics must be finite with positive focal lengths";
  for (double c : coeffs) ESVO_CHECK(std::isfinite(c)) << "distortion coefficients must be finite";
}

Vec2 CameraModel::distort(const Vec2& ab) const noexcept {
  const double a = ab.x();
  const double b = ab.y();
  switch (model_) {
    case DistortionModel::None:
      return ab;
    case DistortionModel::RadTan: {
      const double k1 = coeffs_[0], k2 = coeffs_[1], p1 = coeffs_[2], p2 = coeffs_[3];
      const double r2 = a * a + b * b;
      const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
      return {a * radial + 2.0 * p1 * a * b + p2 * (r2 + 2.0 * a * a),
              b * radial + p1 * (r2 + 2.0 * b * b) + 2.0 * p2 * a * b};
    }
    case DistortionModel::Equidistant: {
      const double r = std::sqrt(a * a + b * b);
      if (r < 1e-12) return ab;
      const double theta = std::atan(r);
      const double t2 = theta * theta;
      const double theta_d =
          theta * (1.0 + t2 * (coeffs_[0] + t2 * (coeffs_[1] + t2 * (coeffs_[2] + t2 * coeffs_[3]))));
      const double s = theta_d / r;
      return {a * s, b * s};
    }
  }
  return ab;
}

std::optional<Vec2> CameraModel::undistort(const Vec2& ab_d) const noexcept {
  if (model_ == DistortionModel::None) return ab_d;
  if (model_ == DistortionModel::Equidistant) {
    // Solve θ_d = θ (1 + k1 θ² + ...) for θ, then r = tan θ.
    const double theta_d = ab_d.norm();
    if (theta_d < 1e-12) return ab_d;
    double theta = theta_d;
    for (int it = 0; it < 20; ++it) {
      const double t2 = theta * theta;
      const double k1 = coeffs_[0], k2 = coeffs_[1], k3 = coeffs_[2], k4 = coeffs_[3];
      const double f = theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4)))) - theta_d;
      const double df = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)));
      if (std::abs(df) < 1e-12) return std::nullopt;
      const double step = f / df;
      theta -= step;
      if (std::abs(step) < 1e-14) break;
    }
    if (!std::isfinite(theta) || theta < 0.0 || theta >= 1.5707963) return std::nullopt;
    const double r = std::tan(theta);
    return Vec2(ab_d * (r / theta_d));
  }
  // RadTan: Gauss-Newton on distort(ab) = ab_d with the analytic 2x2 Jacobian.
  Vec2 ab = ab_d;
  const double k1 = coeffs_[0], k2 = coeffs_[1], p1 = coeffs_[2], p2 = coeffs_[3];
  for (int it = 0; it < 30; ++it) {
    const double a = ab.x(), b = ab.y();
    const double r2 = a * a + b * b;
    const double radial = 1.0 + k1 * r2 + k2 * r2 * r2;
    const double dradial = k1 + 2.0 * k2 * r2;  // d radial / d r2
    Mat2 J;
    J(0, 0) = radial + 2.0 * a * a * dradial + 2.0 * p1 * b + 6.0 * p2 * a;
    J(0, 1) = 2.0 * a * b * dradial + 2.0 * p1 * a + 2.0 * p2 * b;
    J(1, 0) = 2.0 * a * b * dradial + 2.0 * p1 * a + 2.0 * p2 * b;
    J(1, 1) = radial + 2.0 * b * b * dradial + 6.0 * p1 * b + 2.0 * p2 * a;
    const Vec2 residual = distort(ab) - ab_d;
    const double det = J.determinant();
    if (std::abs(det) < 1e-12) return std::nullopt;
    const Vec2 step = J.inverse() * residual;
    ab -= step;
    if (step.squaredNorm() < 1e-28) break;
  }
  if (!ab.allFinite() || (distort(ab) - ab_d).norm() > 1e-9) return std::nullopt;
  return ab;
}

std::optional<Vec2> CameraModel::project(const Vec3& p_cam) const noexcept {
  if (!(p_cam.z() > 1e-9)) return std::nullopt;
  const Vec2 d = distort(Vec2(p_cam.x() / p_cam.z(), p_cam.y() / p_cam.z()));
  return Vec2(K_.fx * d.x() + K_.cx, K_.fy * d.y() + K_.cy);
}

std::optional<Vec3> CameraModel::unproject(const Vec2& pixel) const noexcept {
  const Vec2 ab_d((pixel.x() - K_.cx) / K_.fx, (pixel.y() - K_.cy) / K_.fy);
  const auto ab = undistort(ab_d);
  if (!ab) return std::nullopt;
  return Vec3(ab->x(), ab->y(), 1.0);
}

}  // namespace esvo
