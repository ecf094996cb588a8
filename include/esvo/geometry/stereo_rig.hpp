#pragma once
// The calibrated stereo pair of event cameras and its rectification.
//
// Frames: `left` / `right` are the raw (unrectified) camera frames; `rect_left` / `rect_right` the
// rectified ones, which differ from the raw ones by a pure rotation (R_rect_left maps raw-left points
// into the rectified-left frame). In the rectified pair the right camera centre sits at
// x = +baseline_m of the rectified left frame, i.e. p_rect_right = p_rect_left - (baseline_m, 0, 0),
// and both rectified views share K_rect.
//
//   MVSEC camchain: T_right_left = T_cn_cnm1 of cam1, R_rect_* = rectification_matrix,
//                   K_rect = projection_matrix[:, :3], baseline_m = -P1[0,3] / P1[0,0]
//   DSEC cam_to_cam: T_right_left = T_30 = T_32 T_21 T_10, R_rect_* = R_rect0 / R_rect3, K_rect = camRect0

#include <optional>
#include <vector>

#include "esvo/geometry/camera.hpp"
#include "esvo/geometry/se3.hpp"

namespace esvo {

struct StereoRig {
  CameraModel left;
  CameraModel right;
  SE3 T_right_left;          // p_right = T_right_left * p_left (raw frames)
  SO3 R_rect_left;           // raw left -> rectified left
  SO3 R_rect_right;          // raw right -> rectified right
  PinholeIntrinsics K_rect;  // intrinsics of both rectified views
  SensorSize rect_size;      // size of the rectified images
  double baseline_m = 0.0;

  [[nodiscard]] double focal_baseline_px_m() const noexcept { return K_rect.fx * baseline_m; }
  // |R_rect_right R_right_left R_rect_leftᵀ - I|max: 0 for a consistent rectification.
  [[nodiscard]] double rectification_error() const noexcept;
};

// A rectification of `left` / `right` (Bouguet-style: both views rotated half-way to a common
// orientation whose x axis is the baseline), for rigs that come without one (the simulator).
// K_rect: focal length and centre chosen by the caller (usually close to the raw ones).
[[nodiscard]] StereoRig make_rectified_rig(const CameraModel& left, const CameraModel& right, const SE3& T_right_left,
                                           const PinholeIntrinsics& K_rect, SensorSize rect_size);

// Per-pixel lookup tables of one camera between raw pixels and rectified pixels.
//   raw_to_rect(x, y): where the raw integer pixel lands in the rectified image (may be outside it).
//   rect_to_raw(u, v): which raw position the rectified integer pixel sees (may be outside the sensor).
// Entries that cannot be computed (undistortion failed, behind the camera) are NaN.
class RectificationLut {
 public:
  RectificationLut() = default;
  RectificationLut(const CameraModel& raw, const SO3& R_rect_raw, const PinholeIntrinsics& K_rect,
                   SensorSize rect_size);
  // From an official forward map (MVSEC *_x_map/_y_map, DSEC rectify_map): raw_to_rect is taken from
  // the map, rect_to_raw is still computed from the model.
  [[nodiscard]] static RectificationLut with_forward_map(const CameraModel& raw, const SO3& R_rect_raw,
                                                         const PinholeIntrinsics& K_rect, SensorSize rect_size,
                                                         std::vector<float> map_x, std::vector<float> map_y);

  [[nodiscard]] const SensorSize& raw_size() const noexcept { return raw_size_; }
  [[nodiscard]] const SensorSize& rect_size() const noexcept { return rect_size_; }
  [[nodiscard]] float raw_to_rect_x(int x, int y) const noexcept { return fwd_x_[idx(raw_size_, x, y)]; }
  [[nodiscard]] float raw_to_rect_y(int x, int y) const noexcept { return fwd_y_[idx(raw_size_, x, y)]; }
  [[nodiscard]] float rect_to_raw_x(int u, int v) const noexcept { return inv_x_[idx(rect_size_, u, v)]; }
  [[nodiscard]] float rect_to_raw_y(int u, int v) const noexcept { return inv_y_[idx(rect_size_, u, v)]; }

 private:
  static std::size_t idx(const SensorSize& s, int x, int y) noexcept {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(s.width_px) + static_cast<std::size_t>(x);
  }
  SensorSize raw_size_;
  SensorSize rect_size_;
  std::vector<float> fwd_x_, fwd_y_;  // raw -> rect, raw_size
  std::vector<float> inv_x_, inv_y_;  // rect -> raw, rect_size
};

// Rectified pixel of a raw pixel position (through the model, not a table); nullopt on failure.
[[nodiscard]] std::optional<Vec2> rectify_point(const CameraModel& raw, const SO3& R_rect_raw,
                                                const PinholeIntrinsics& K_rect, const Vec2& raw_px) noexcept;

}  // namespace esvo
