#include "esvo/geometry/stereo_rig.hpp"

#include <cmath>
#include <limits>

#include "esvo/common/check.hpp"

namespace esvo {

double StereoRig::rectification_error() const noexcept {
  const Mat3 E = R_rect_right.matrix() * T_right_left.rotation_matrix() * R_rect_left.matrix().transpose();
  return (E - Mat3::Identity()).cwiseAbs().maxCoeff();
}

StereoRig make_rectified_rig(const CameraModel& left, const CameraModel& right, const SE3& T_right_left,
                             const PinholeIntrinsics& K_rect, SensorSize rect_size) {
  // Split the relative rotation in half so that both views turn by the same amount.
  const SO3 R_right_left = T_right_left.so3();
  const Vec3 omega = R_right_left.log();
  const SO3 r_half_left = SO3::exp(0.5 * omega);    // left -> "middle"
  const SO3 r_half_right = SO3::exp(-0.5 * omega);  // right -> "middle"
  // Baseline in the middle frame: position of the left centre seen from the right, rotated.
  const Vec3 t_mid = r_half_right * T_right_left.translation();  // p_mid_right = p_mid_left + t_mid
  ESVO_CHECK(t_mid.norm() > 1e-9) << "stereo baseline must be non-zero";
  // New x axis along -t (the right camera sits at +x in the left frame, so t points to -x).
  const Vec3 e1 = -t_mid.normalized();
  Vec3 e2 = Vec3::UnitZ().cross(e1);
  e2.normalize();
  const Vec3 e3 = e1.cross(e2);
  Mat3 R_new_mid;
  R_new_mid.row(0) = e1.transpose();
  R_new_mid.row(1) = e2.transpose();
  R_new_mid.row(2) = e3.transpose();
  const SO3 R_new = SO3::from_matrix(R_new_mid, 1e-9);
  StereoRig rig;
  rig.left = left;
  rig.right = right;
  rig.T_right_left = T_right_left;
  rig.R_rect_left = R_new * r_half_left;
  rig.R_rect_right = R_new * SO3::exp(-0.5 * omega);
  rig.K_rect = K_rect;
  rig.rect_size = rect_size;
  rig.baseline_m = t_mid.norm();
  return rig;
}

std::optional<Vec2> rectify_point(const CameraModel& raw, const SO3& R_rect_raw, const PinholeIntrinsics& K_rect,
                                  const Vec2& raw_px) noexcept {
  const auto ray = raw.unproject(raw_px);
  if (!ray) return std::nullopt;
  const Vec3 r = R_rect_raw * *ray;
  if (!(r.z() > 1e-9)) return std::nullopt;
  return Vec2(K_rect.fx * r.x() / r.z() + K_rect.cx, K_rect.fy * r.y() / r.z() + K_rect.cy);
}

RectificationLut::RectificationLut(const CameraModel& raw, const SO3& R_rect_raw, const PinholeIntrinsics& K_rect,
                                   SensorSize rect_size)
    : raw_size_(raw.size()), rect_size_(rect_size) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  const auto n_raw = static_cast<std::size_t>(raw_size_.width_px) * static_cast<std::size_t>(raw_size_.height_px);
  fwd_x_.assign(n_raw, kNaN);
  fwd_y_.assign(n_raw, kNaN);
  for (int y = 0; y < raw_size_.height_px; ++y) {
    for (int x = 0; x < raw_size_.width_px; ++x) {
      if (const auto p = rectify_point(raw, R_rect_raw, K_rect, Vec2(x, y))) {
        fwd_x_[idx(raw_size_, x, y)] = static_cast<float>(p->x());
        fwd_y_[idx(raw_size_, x, y)] = static_cast<float>(p->y());
      }
    }
  }
  const auto n_rect = static_cast<std::size_t>(rect_size.width_px) * static_cast<std::size_t>(rect_size.height_px);
  inv_x_.assign(n_rect, kNaN);
  inv_y_.assign(n_rect, kNaN);
  const SO3 R_raw_rect = R_rect_raw.inverse();
  for (int v = 0; v < rect_size.height_px; ++v) {
    for (int u = 0; u < rect_size.width_px; ++u) {
      const Vec3 ray_rect((u - K_rect.cx) / K_rect.fx, (v - K_rect.cy) / K_rect.fy, 1.0);
      if (const auto p = raw.project(R_raw_rect * ray_rect)) {
        inv_x_[idx(rect_size, u, v)] = static_cast<float>(p->x());
        inv_y_[idx(rect_size, u, v)] = static_cast<float>(p->y());
      }
    }
  }
}

RectificationLut RectificationLut::with_forward_map(const CameraModel& raw, const SO3& R_rect_raw,
                                                    const PinholeIntrinsics& K_rect, SensorSize rect_size,
                                                    std::vector<float> map_x, std::vector<float> map_y) {
  RectificationLut lut(raw, R_rect_raw, K_rect, rect_size);
  const auto n = static_cast<std::size_t>(raw.size().width_px) * static_cast<std::size_t>(raw.size().height_px);
  ESVO_CHECK(map_x.size() == n && map_y.size() == n) << "rectification map size does not match the sensor";
  lut.fwd_x_ = std::move(map_x);
  lut.fwd_y_ = std::move(map_y);
  return lut;
}

}  // namespace esvo
