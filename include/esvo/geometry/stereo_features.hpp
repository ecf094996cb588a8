#pragma once
// Data exchanged between the frontend (which finds them) and the estimation (which uses them):
// the rectified stereo camera model and circularly matched feature quads.

#include <cstdint>
#include <optional>

#include "esvo/geometry/stereo_rig.hpp"
#include "esvo/geometry/types.hpp"

namespace esvo {

// The ideal rectified stereo pair: both views share (f, cx, cy); the right camera sits at
// x = +baseline_m in the rectified left frame, so a point p in rectified-left coordinates projects to
//   left:  (f x/z + cx, f y/z + cy)      right: (f (x - b)/z + cx, f y/z + cy),  disparity d = f b / z.
struct RectifiedStereoCamera {
  double f = 0.0;  // fx == fy of K_rect (MVSEC and DSEC rectified views are square-pixel)
  double cx = 0.0;
  double cy = 0.0;
  double baseline_m = 0.0;

  [[nodiscard]] static RectifiedStereoCamera from_rig(const StereoRig& rig) noexcept {
    return {rig.K_rect.fx, rig.K_rect.cx, rig.K_rect.cy, rig.baseline_m};
  }
  // Rectified left pixel of a point in the rectified left frame (z must be > 0).
  [[nodiscard]] Vec2 project_left(const Vec3& p) const noexcept {
    return {f * p.x() / p.z() + cx, f * p.y() / p.z() + cy};
  }
  [[nodiscard]] Vec2 project_right(const Vec3& p) const noexcept {
    return {f * (p.x() - baseline_m) / p.z() + cx, f * p.y() / p.z() + cy};
  }
  // Point in the rectified left frame from a left pixel and the disparity d = u_left - u_right > 0.
  [[nodiscard]] Vec3 triangulate(const Vec2& left_px, double disparity_px) const noexcept {
    const double z = f * baseline_m / disparity_px;
    return {(left_px.x() - cx) * z / f, (left_px.y() - cy) * z / f, z};
  }
};

// One feature matched circularly: L(t) -> R(t) -> R(t-dt) -> L(t-dt) -> L(t). All positions are
// rectified pixels. `prev_*` are at the previous estimate time, `cur_*` at the current one.
struct QuadMatch {
  Vec2 prev_left = Vec2::Zero();
  Vec2 prev_right = Vec2::Zero();
  Vec2 cur_left = Vec2::Zero();
  Vec2 cur_right = Vec2::Zero();
  std::uint32_t id = 0;  // index of the current left feature (deterministic order)
};

}  // namespace esvo
