#pragma once
// Smooth 6-DoF trajectories of the raw left camera, T_world_cam(t), evaluated analytically at any
// time t_us (µs from the start of the sequence, 0 = first event time).
//
//   drone: Lissajous-like position inside the inner region of the room, yaw from a sum of sines,
//          small roll/pitch; hover segments are a time warp s(t) whose rate drops to 1 % (smooth
//          raised-cosine ramps), so the motion nearly stops (position and attitude alike).
//   car:   arc length s(t) = ∫ v(t) with v(t) in speed·(1 ± variation), position on the scene's street
//          path with a small lateral sway, heading along the path, small pitch/roll.
//   translation / rotation / constant_velocity: T(t) = exp(t ξ) with a constant body twist ξ = (v, ω);
//          the world frame is the start camera frame.
//
// Camera axes: x right, y down, z forward. World (drone, car): z up.

#include <cstdint>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/sim/options.hpp"
#include "esvo/sim/scene.hpp"

namespace esvo::sim {

class Trajectory {
 public:
  // Draws from the "sim/trajectory" stream of `seed`. The car needs the scene's street path.
  Trajectory(const TrajectoryOptions& options, std::int64_t duration_us, const Scene& scene, std::uint64_t seed);

  [[nodiscard]] SE3 pose(std::int64_t t_us) const;
  // Body twist (ν, ω) in the camera frame at t (central differences over ±50 µs) [m/s, rad/s].
  [[nodiscard]] Vec6 twist(std::int64_t t_us) const;
  // Hover cores [t0, t1] in µs from the start (drone only).
  [[nodiscard]] const std::vector<TimeWindow>& hover_intervals() const noexcept { return hovers_; }
  [[nodiscard]] std::int64_t duration_us() const noexcept { return duration_us_; }

 private:
  [[nodiscard]] double warped_time(double t_s) const noexcept;  // drone: s(t)
  SE3 drone_pose(double t_s) const;
  SE3 car_pose(double t_s) const;

  TrajectoryOptions options_;
  std::int64_t duration_us_;
  const StreetPath* street_ = nullptr;
  std::vector<TimeWindow> hovers_;
  // drone
  struct Sine {
    double amp, freq, phase;
  };
  std::vector<Sine> px_, py_, pz_, yaw_, pitch_, roll_;
  double yaw0_ = 0.0, z0_ = 1.5, rate_scale_ = 1.0;
  // car
  std::vector<Sine> speed_, sway_, bump_;
  double s0_ = 20.0;
};

}  // namespace esvo::sim
