#include "esvo/sim/presets.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/error.hpp"

namespace esvo::sim {

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> kNames = {"mvsec_indoor_flying", "dsec_driving", "tiny_mvsec",
                                                  "tiny_dsec",           "unit_edge",    "unit_square"};
  return kNames;
}

SimOptions preset_options(const std::string& name, double duration_s) {
  SimOptions o;
  o.duration_s = duration_s;
  if (name == "mvsec_indoor_flying") {
    o.scene.kind = SceneKind::Room;
    o.trajectory.kind = TrajectoryKind::Drone;
    o.trajectory.num_hovers = std::max(1, static_cast<int>(std::floor(duration_s / 15.0)));
    o.rig.kind = RigKind::Mvsec;
    // Calibrated to a few hundred thousand events/s per camera (MVSEC indoor_flying-like).
    o.scene.texture_fill = 0.5;
    o.scene.texture_contrast = 0.3;
    o.events.threshold_pos = 0.3;
    o.events.threshold_neg = 0.3;
  } else if (name == "dsec_driving") {
    o.scene.kind = SceneKind::Street;
    o.scene.texture_cell_m = 1.0;
    o.scene.texture_fill = 0.5;
    o.scene.texture_contrast = 0.3;
    o.scene.hood_angle_rad = 0.3;
    o.trajectory.kind = TrajectoryKind::Car;
    o.trajectory.speed_mps = 10.0;
    o.trajectory.speed_variation = 0.5;
    o.trajectory.tilt_rad = 0.01;
    o.rig.kind = RigKind::Dsec;
    o.events.threshold_pos = 0.3;
    o.events.threshold_neg = 0.3;
    o.events.num_hot_pixels = 8;
  } else if (name == "tiny_mvsec") {
    o.scene.kind = SceneKind::Room;
    o.scene.num_boxes = 5;
    o.scene.texture_cell_m = 1.6;
    o.scene.texture_fill = 0.6;
    o.trajectory.kind = TrajectoryKind::Drone;
    o.trajectory.speed_mps = 0.35;
    o.trajectory.yaw_rate_radps = 0.25;
    o.trajectory.num_hovers = 1;
    o.trajectory.hover_duration_s = std::min(1.0, 0.2 * duration_s);
    o.trajectory.hover_ramp_s = std::min(0.4, 0.1 * duration_s);
    o.rig.kind = RigKind::Mvsec;
    o.events.noise_rate_hz = 0.05;
  } else if (name == "tiny_dsec") {
    o.scene.kind = SceneKind::Street;
    o.scene.texture_cell_m = 2.0;
    o.scene.texture_fill = 0.6;
    o.scene.street_length_m = 300.0;
    o.scene.hood_angle_rad = 0.15;  // nearest visible ground ~9 m: few render steps
    o.trajectory.kind = TrajectoryKind::Car;
    o.trajectory.speed_mps = 3.0;
    o.trajectory.speed_variation = 0.3;
    o.trajectory.tilt_rad = 0.005;
    o.rig.kind = RigKind::Dsec;
    o.events.threshold_pos = 0.25;
    o.events.threshold_neg = 0.25;
    o.events.max_motion_px = 0.8;
  } else if (name == "unit_edge") {
    o.scene.kind = SceneKind::Edge;
    o.scene.plane_depth_m = 2.0;
    o.trajectory.kind = TrajectoryKind::Translation;
    o.trajectory.velocity_mps = {0.2, 0.0, 0.0};
    o.rig.kind = RigKind::Pinhole;
    o.events.noise_rate_hz = 0.0;
    o.events.num_hot_pixels = 0;
    o.events.threshold_sigma = 0.0;
  } else if (name == "unit_square") {
    o.scene.kind = SceneKind::Square;
    o.scene.plane_depth_m = 2.0;
    o.scene.square_size_m = 0.5;
    o.trajectory.kind = TrajectoryKind::ConstantVelocity;
    o.trajectory.velocity_mps = {0.15, -0.05, 0.1};
    o.trajectory.angular_velocity_radps = {0.02, 0.05, 0.1};
    o.rig.kind = RigKind::Pinhole;
    o.events.noise_rate_hz = 0.0;
    o.events.num_hot_pixels = 0;
  } else {
    std::string known;
    for (const auto& n : preset_names()) known += (known.empty() ? "" : ", ") + n;
    throw ConfigError("--preset", {{"--preset", "= \"" + name + "\": unknown preset; known: " + known}});
  }
  return o;
}

OutputFormat preset_format(const std::string& name) {
  return name.rfind("dsec", 0) == 0 || name == "tiny_dsec" ? OutputFormat::Dsec : OutputFormat::Mvsec;
}

}  // namespace esvo::sim
