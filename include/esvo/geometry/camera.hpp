#pragma once
// Camera models of the raw (distorted) event cameras: pinhole intrinsics with no distortion,
// radial-tangential (radtan, DSEC; OpenCV's k1 k2 p1 p2) or equidistant (fisheye, MVSEC; Kalibr /
// cv::fisheye's k1..k4).
//
//   project:   p_cam (z > 0) -> normalised (a, b) = (x/z, y/z) -> distorted (a_d, b_d) -> pixel
//              u = fx * a_d + cx,  v = fy * b_d + cy
//   equidistant: r = |(a, b)|, θ = atan(r), θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸), (a_d, b_d) = θ_d / r (a, b)
//   radtan:    r² = a² + b², radial = 1 + k1 r² + k2 r⁴,
//              a_d = a radial + 2 p1 a b + p2 (r² + 2 a²),  b_d = b radial + p1 (r² + 2 b²) + 2 p2 a b
//   unproject: pixel -> distorted normalised -> undistorted (a, b) by Newton iterations; returns the
//              ray (a, b, 1) (not unit length).
// Pixel convention: (0, 0) is the centre of the top-left pixel (OpenCV, Kalibr, the datasets' maps).

#include <array>
#include <optional>
#include <string_view>

#include "esvo/common/types.hpp"
#include "esvo/geometry/types.hpp"

namespace esvo {

enum class DistortionModel { None, RadTan, Equidistant };

[[nodiscard]] std::string_view distortion_name(DistortionModel m) noexcept;

struct PinholeIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  [[nodiscard]] Mat3 matrix() const noexcept;
  bool operator==(const PinholeIntrinsics&) const = default;
};

class CameraModel {
 public:
  CameraModel() = default;
  // Throws esvo::Error if the intrinsics are not finite and positive or the size is empty.
  CameraModel(SensorSize size, PinholeIntrinsics K, DistortionModel model, std::array<double, 4> coeffs);

  [[nodiscard]] const SensorSize& size() const noexcept { return size_; }
  [[nodiscard]] const PinholeIntrinsics& intrinsics() const noexcept { return K_; }
  [[nodiscard]] DistortionModel distortion() const noexcept { return model_; }
  [[nodiscard]] const std::array<double, 4>& coeffs() const noexcept { return coeffs_; }

  // Normalised undistorted (a, b) -> normalised distorted.
  [[nodiscard]] Vec2 distort(const Vec2& ab) const noexcept;
  // Inverse of distort (Newton iterations); nullopt if it does not converge.
  [[nodiscard]] std::optional<Vec2> undistort(const Vec2& ab_distorted) const noexcept;

  // Raw pixel of a point in the camera frame; nullopt behind the camera (z <= 1e-9). The pixel may lie
  // outside the sensor: check with size().contains or in_image().
  [[nodiscard]] std::optional<Vec2> project(const Vec3& p_cam) const noexcept;
  // Ray (a, b, 1) through a raw pixel; nullopt if undistortion fails.
  [[nodiscard]] std::optional<Vec3> unproject(const Vec2& pixel) const noexcept;

  [[nodiscard]] bool in_image(const Vec2& pixel, double margin_px = 0.0) const noexcept {
    return pixel.x() >= -0.5 + margin_px && pixel.y() >= -0.5 + margin_px &&
           pixel.x() < size_.width_px - 0.5 - margin_px && pixel.y() < size_.height_px - 0.5 - margin_px;
  }

  bool operator==(const CameraModel&) const = default;

 private:
  SensorSize size_;
  PinholeIntrinsics K_;
  DistortionModel model_ = DistortionModel::None;
  std::array<double, 4> coeffs_{};
};

}  // namespace esvo
