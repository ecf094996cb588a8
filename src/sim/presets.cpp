#include "esvo/sim/presets.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"

namespace esvo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The MVSEC-like preset before its event-rate calibration (0.4-0.5 M events/s per camera).
SimOptions mvsec_v1(double duration_s) {
  SimOptions o;
  o.duration_s = duration_s;
  o.scene.kind = SceneKind::Room;
  o.trajectory.kind = TrajectoryKind::Drone;
  o.trajectory.num_hovers = std::max(1, static_cast<int>(std::floor(duration_s / 15.0)));
  o.rig.kind = RigKind::Mvsec;
  o.scene.texture_fill = 0.5;
  o.scene.texture_contrast = 0.3;
  o.events.threshold_pos = 0.3;
  o.events.threshold_neg = 0.3;
  return o;
}

SimOptions dsec_driving(double duration_s) {
  SimOptions o;
  o.duration_s = duration_s;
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
  return o;
}

// MVSEC indoor_flying-like, calibrated to the real event rate (~0.2-0.26 M events/s per camera over
// 20 s; README, simulator section): v1 with higher contrast thresholds.
SimOptions mvsec_calibrated(double duration_s) {
  SimOptions o = mvsec_v1(duration_s);
  o.events.threshold_pos = 0.45;
  o.events.threshold_neg = 0.45;
  return o;
}

// Log-uniform in [lo, hi].
double log_uniform(Rng& rng, double lo, double hi) { return std::exp(rng.uniform(std::log(lo), std::log(hi))); }

// A rotation vector of uniform random direction and a length uniform in [0, max_deg] degrees.
std::vector<double> small_rotation_deg(Rng& rng, double max_deg) {
  const double z = rng.uniform(-1.0, 1.0);
  const double phi = rng.uniform(0.0, 2.0 * kPi);
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  const double a = rng.uniform(0.0, max_deg);
  return {a * r * std::cos(phi), a * r * std::sin(phi), a * z};
}

// Shared by both varied presets: sensor non-idealities and the rig's rotation. The contrast threshold
// is c (drawn in [threshold_lo, threshold_hi]) times sqrt(motion_ratio), the image motion relative to
// the base preset's, so that faster sequences do not leave the event-rate range (the rate grows about
// linearly with the image motion).
void vary_events_and_rig(Rng& rng, SimOptions* o, double threshold_lo, double threshold_hi, double motion_ratio) {
  const double c = rng.uniform(threshold_lo, threshold_hi) * std::sqrt(motion_ratio);
  o->events.threshold_pos = c * rng.uniform(0.95, 1.05);
  o->events.threshold_neg = c * rng.uniform(0.95, 1.05);
  o->events.threshold_sigma = rng.uniform(0.02, 0.05);
  o->events.right_threshold_scale = rng.uniform(0.85, 1.15);
  o->events.noise_rate_hz = log_uniform(rng, 0.05, 1.0);
  o->events.num_hot_pixels = static_cast<int>(rng.uniform_index(51));
  o->rig.right_rotation_deg = small_rotation_deg(rng, 0.5);
}

// MVSEC-like sequence whose options are drawn from `seed` (ranges: README, simulator section).
SimOptions mvsec_varied(double duration_s, std::uint64_t seed) {
  SimOptions o = mvsec_calibrated(duration_s);
  Rng rng = Rng::derive(seed, "sim/variation");
  o.scene.room_width_m = rng.uniform(5.0, 9.0);
  o.scene.room_length_m = rng.uniform(6.5, 11.0);
  o.scene.room_height_m = rng.uniform(2.6, 4.0);
  o.scene.num_boxes = 4 + static_cast<int>(rng.uniform_index(13));
  o.scene.texture_cell_m = rng.uniform(0.6, 1.4);
  o.scene.texture_fill = rng.uniform(0.3, 0.6);
  o.scene.texture_contrast = rng.uniform(0.2, 0.35);
  // Mean speed 0.3-1.3 m/s: the flight's peaks are ~1.5 times its mean, so up to ~2 m/s.
  const double speed = rng.uniform(0.3, 1.3);
  o.trajectory.speed_mps = speed;
  // The drone's yaw follows the same time warp as its position, so its peak rate is about
  // 0.8 yaw_rate_radps * speed / (0.5 m/s * room scale); drawn for a peak of 15-60 deg/s.
  const double room_scale = std::sqrt(o.scene.room_width_m * o.scene.room_length_m / 63.0);
  const double peak_yaw_radps = rng.uniform(15.0, 60.0) * kPi / 180.0;
  o.trajectory.yaw_rate_radps = 1.2 * peak_yaw_radps * 0.5 * room_scale / speed;
  o.trajectory.tilt_rad = rng.uniform(0.02, 0.08);
  o.trajectory.hover_duration_s = rng.uniform(1.5, 2.5);
  o.rig.lens = rng.uniform01() < 0.5 ? RigLens::Equidistant : RigLens::RadTan;
  // Image motion ~ speed / 2.5 m (the room's typical depth) + 0.6 yaw peak [rad/s]; the calibrated
  // preset: 0.5 m/s and a ~20 deg/s peak.
  const double motion_ratio = (speed / 2.5 + 0.6 * peak_yaw_radps) / (0.5 / 2.5 + 0.6 * 20.0 * kPi / 180.0);
  vary_events_and_rig(rng, &o, 0.32, 0.46, motion_ratio);
  return o;
}

// DSEC-like sequence whose options are drawn from `seed`.
SimOptions dsec_varied(double duration_s, std::uint64_t seed) {
  SimOptions o = dsec_driving(duration_s);
  Rng rng = Rng::derive(seed, "sim/variation");
  o.scene.street_half_width_m = rng.uniform(5.0, 10.0);
  o.scene.setback_spread_m = rng.uniform(3.0, 12.0);
  o.scene.gap_probability = rng.uniform(0.15, 0.45);
  o.scene.texture_cell_m = rng.uniform(0.7, 1.4);
  o.scene.texture_fill = rng.uniform(0.35, 0.6);
  o.scene.texture_contrast = rng.uniform(0.2, 0.35);
  o.scene.turn_angle_rad = rng.uniform(0.6, 1.6);
  o.scene.turn_spacing_m = rng.uniform(40.0, 100.0);
  // Mean speed and variation with a peak of at most 20 m/s; the turn radius gives a peak yaw rate of
  // about 1.875 v / radius, drawn as 15-30 deg/s at the speed halfway between the mean and the peak.
  const double speed = rng.uniform(6.0, 18.0);
  const double variation = std::min(rng.uniform(0.1, 0.4), 20.0 / speed - 1.0);
  o.trajectory.speed_mps = speed;
  o.trajectory.speed_variation = variation;
  const double peak_yaw_radps = rng.uniform(15.0, 30.0) * kPi / 180.0;
  o.scene.turn_radius_min_m = std::max(5.0, 1.875 * speed * (1.0 + 0.5 * variation) / peak_yaw_radps);
  o.scene.turn_radius_spread_m = 0.2 * o.scene.turn_radius_min_m;
  o.trajectory.tilt_rad = rng.uniform(0.005, 0.02);
  vary_events_and_rig(rng, &o, 0.22, 0.34, speed / 10.0);
  return o;
}

}  // namespace

const std::vector<std::string>& preset_names() {
  static const std::vector<std::string> kNames = {"mvsec_indoor_flying", "mvsec_indoor_flying_v1",
                                                  "mvsec_varied",        "dsec_driving",
                                                  "dsec_varied",         "tiny_mvsec",
                                                  "tiny_dsec",           "unit_edge",
                                                  "unit_square"};
  return kNames;
}

SimOptions preset_options(const std::string& name, double duration_s, std::uint64_t seed) {
  SimOptions o;
  o.duration_s = duration_s;
  if (name == "mvsec_indoor_flying") {
    o = mvsec_calibrated(duration_s);
  } else if (name == "mvsec_indoor_flying_v1") {
    o = mvsec_v1(duration_s);
  } else if (name == "mvsec_varied") {
    o = mvsec_varied(duration_s, seed);
  } else if (name == "dsec_varied") {
    o = dsec_varied(duration_s, seed);
  } else if (name == "dsec_driving") {
    o = dsec_driving(duration_s);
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
