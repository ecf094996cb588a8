#pragma once
// Options of the stereo event-camera simulator, layered as in COLMAP's synthetic generator:
//
//   scene (what is seen) -> trajectory (how the left camera moves) -> rig (the two raw cameras)
//   -> event model (how log-intensity changes become events)
//
// Every layer is a plain aggregate with in-class defaults and a visit_fields() list, so that
// config::parse_struct / struct_to_json work on it and sim.json embeds the exact options used. Every
// layer draws its randomness from its own seed stream (Rng::derive(seed, "sim/<layer>", ...)): changing
// the scene never reshuffles the event thresholds, and so on.

#include <cstdint>
#include <string>
#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::sim {

// ---------------------------------------------------------------------------------------------
enum class SceneKind { Room, Street, Edge, Square };
inline constexpr config::EnumNames<SceneKind, 4> kSceneKindNames{{{"room", SceneKind::Room},
                                                                  {"street", SceneKind::Street},
                                                                  {"edge", SceneKind::Edge},
                                                                  {"square", SceneKind::Square}}};

// room: a closed room (walls, floor, ceiling) with furniture-like boxes, depths ~1-6 m (MVSEC-like).
// street: ground plane and building facades at varied setbacks with gaps along the car path
//         (DSEC-like depths 3-60 m), sky where nothing is hit.
// edge / square (unit tests): one fronto-parallel plane at plane_depth_m in front of the start pose:
//   edge: dark for x < edge_offset_m, bright for x >= (world x of the start camera frame);
//   square: a bright square of side square_size_m centred on the optical axis on a dark plane.
struct SceneOptions {
  SceneKind kind = SceneKind::Room;
  // room
  double room_width_m = 7.0;   // along world x
  double room_length_m = 9.0;  // along world y
  double room_height_m = 3.2;
  int num_boxes = 10;
  // street (world x is the start direction of the car)
  double street_half_width_m = 7.0;  // minimum facade setback from the path centre
  double setback_spread_m = 8.0;     // extra setback, uniform in [0, spread]
  double gap_probability = 0.3;      // probability of a gap instead of a building
  double street_length_m = 1200.0;   // length of the path that is lined with buildings
  double hood_angle_rad = 0.0;       // street: rays this far below the optical axis see the car's hood (0: none)
  double turn_angle_rad = 1.2;       // typical turn angle of the street
  double turn_spacing_m = 120.0;     // mean distance between turns
  // Turn radius (turn length / |angle|), uniform in [min, min + spread]; the car's peak yaw rate in a
  // turn is about 1.875 v / radius (the heading follows a C2 smooth step).
  double turn_radius_min_m = 20.0;
  double turn_radius_spread_m = 25.0;
  // textures: random rectangles at three scales per surface (cell sizes texture_cell_m * {1, 1/3, 1/9})
  double texture_cell_m = 0.9;
  double texture_fill = 0.7;       // probability that a texture cell holds a rectangle
  double texture_contrast = 0.35;  // max |intensity step| of one rectangle (base ~0.5)
  // test scenes
  double plane_depth_m = 3.0;
  double edge_offset_m = 0.0;
  double square_size_m = 0.6;
  double dark_intensity = 0.1;
  double bright_intensity = 0.9;
  bool operator==(const SceneOptions&) const = default;
};

template <class V>
void visit_fields(V& v, SceneOptions& s) {
  v.enumeration("kind", s.kind, kSceneKindNames, "scene: room, street, edge (test), square (test)");
  v.field("room_width_m", s.room_width_m, "room extent along world x [m]", config::greater_than(1.0));
  v.field("room_length_m", s.room_length_m, "room extent along world y [m]", config::greater_than(1.0));
  v.field("room_height_m", s.room_height_m, "room height [m]", config::greater_than(1.0));
  v.field("num_boxes", s.num_boxes, "furniture-like boxes in the room", config::in_range(0, 200));
  v.field("street_half_width_m", s.street_half_width_m, "minimum facade setback from the path [m]",
          config::greater_than(2.0));
  v.field("setback_spread_m", s.setback_spread_m, "extra random facade setback [m]", config::at_least(0.0));
  v.field("gap_probability", s.gap_probability, "probability of a gap between buildings", config::in_range(0.0, 0.95));
  v.field("street_length_m", s.street_length_m, "length of the built-up path [m]", config::greater_than(10.0));
  v.field(
      "hood_angle_rad", s.hood_angle_rad,
      "rays more than this below the optical axis see the vehicle's hood (rigid with the camera, no events); 0 = none",
      config::in_range(0.0, 1.4));
  v.field("turn_angle_rad", s.turn_angle_rad, "street: typical turn angle [rad]", config::in_range(0.0, 3.0));
  v.field("turn_spacing_m", s.turn_spacing_m, "street: mean distance between turns [m]", config::greater_than(5.0));
  v.field("turn_radius_min_m", s.turn_radius_min_m,
          "street: smallest turn radius [m] (peak car yaw rate ~ 1.875 speed / radius)", config::in_range(5.0, 1000.0));
  v.field("turn_radius_spread_m", s.turn_radius_spread_m, "street: turn radius spread above the smallest [m]",
          config::in_range(0.0, 1000.0));
  v.field("texture_cell_m", s.texture_cell_m, "largest texture cell size [m]", config::greater_than(0.005));
  v.field("texture_fill", s.texture_fill, "probability that a texture cell holds a rectangle",
          config::in_range(0.0, 1.0));
  v.field("texture_contrast", s.texture_contrast, "max intensity step of one texture rectangle",
          config::in_range(0.0, 1.0));
  v.field("plane_depth_m", s.plane_depth_m, "test scenes: depth of the plane [m]", config::greater_than(0.05));
  v.field("edge_offset_m", s.edge_offset_m, "edge scene: x of the edge in the start camera frame [m]");
  v.field("square_size_m", s.square_size_m, "square scene: side of the bright square [m]", config::greater_than(0.0));
  v.field("dark_intensity", s.dark_intensity, "test scenes: dark intensity", config::in_range(0.001, 1.0));
  v.field("bright_intensity", s.bright_intensity, "test scenes: bright intensity", config::in_range(0.001, 1.0));
}

// ---------------------------------------------------------------------------------------------
enum class TrajectoryKind { Drone, Car, Translation, Rotation, ConstantVelocity };
inline constexpr config::EnumNames<TrajectoryKind, 5> kTrajectoryKindNames{
    {{"drone", TrajectoryKind::Drone},
     {"car", TrajectoryKind::Car},
     {"translation", TrajectoryKind::Translation},
     {"rotation", TrajectoryKind::Rotation},
     {"constant_velocity", TrajectoryKind::ConstantVelocity}}};

// drone: smooth 6-DoF flight in the room (speed ~0.2-1 m/s, yaw, small roll/pitch), with hover segments
//        (near-zero motion) entered and left with smooth ramps.
// car: driving along the street of the scene (its turns) at 5-15 m/s, small pitch/roll.
// translation / rotation / constant_velocity (tests): the start camera pose is the identity world
//        frame; velocities are given in it (translation: velocity_mps only; rotation: angular only).
struct TrajectoryOptions {
  TrajectoryKind kind = TrajectoryKind::Drone;
  double speed_mps = 0.5;         // drone: mean speed; car: mean speed
  double speed_variation = 0.5;   // relative amplitude of the speed variation
  double yaw_rate_radps = 0.35;   // drone: typical yaw rate amplitude
  double tilt_rad = 0.05;         // roll/pitch amplitude
  int num_hovers = 1;             // drone: hover segments spread over the sequence
  double hover_duration_s = 2.0;  // length of each hover core (ramps of hover_ramp_s on each side)
  double hover_ramp_s = 0.6;
  double camera_height_m = 1.4;                               // car: camera height above the ground
  std::vector<double> velocity_mps{0.5, 0.0, 0.0};            // tests: linear velocity (start camera frame)
  std::vector<double> angular_velocity_radps{0.0, 0.0, 0.0};  // tests: angular velocity
  bool operator==(const TrajectoryOptions&) const = default;
};

template <class V>
void visit_fields(V& v, TrajectoryOptions& t) {
  v.enumeration("kind", t.kind, kTrajectoryKindNames, "motion: drone, car, translation, rotation, constant_velocity");
  v.field("speed_mps", t.speed_mps, "mean speed [m/s]", config::at_least(0.0));
  v.field("speed_variation", t.speed_variation, "relative speed variation", config::in_range(0.0, 0.95));
  v.field("yaw_rate_radps", t.yaw_rate_radps, "drone yaw rate amplitude [rad/s]", config::at_least(0.0));
  v.field("tilt_rad", t.tilt_rad, "roll/pitch amplitude [rad]", config::in_range(0.0, 0.5));
  v.field("num_hovers", t.num_hovers, "drone hover segments", config::in_range(0, 100));
  v.field("hover_duration_s", t.hover_duration_s, "hover core length [s]", config::at_least(0.0));
  v.field("hover_ramp_s", t.hover_ramp_s, "hover entry/exit ramp [s]", config::greater_than(0.0));
  v.field("camera_height_m", t.camera_height_m, "car: camera height [m]", config::greater_than(0.1));
  v.field("velocity_mps", t.velocity_mps, "tests: linear velocity in the start camera frame [m/s]");
  v.field("angular_velocity_radps", t.angular_velocity_radps,
          "tests: angular velocity in the start camera frame [rad/s]");
}

// ---------------------------------------------------------------------------------------------
enum class RigKind { Mvsec, Dsec, Pinhole };
inline constexpr config::EnumNames<RigKind, 3> kRigKindNames{
    {{"mvsec", RigKind::Mvsec}, {"dsec", RigKind::Dsec}, {"pinhole", RigKind::Pinhole}}};

enum class RigLens { Dataset, Equidistant, RadTan };
inline constexpr config::EnumNames<RigLens, 3> kRigLensNames{
    {{"dataset", RigLens::Dataset}, {"equidistant", RigLens::Equidistant}, {"radtan", RigLens::RadTan}}};

// mvsec: the real MVSEC indoor_flying DAVIS pair (346x260, equidistant, 0.1 m baseline).
// dsec: the real DSEC zurich_city_04 event pair (640x480, radtan, 0.6 m baseline).
// pinhole (tests): undistorted cameras of the given size and focal length, right camera at
//        +baseline_m along x, rectified with make_rectified_rig.
// lens (mvsec, dsec): dataset = the real calibration's model (MVSEC equidistant, DSEC radtan);
//        radtan on the MVSEC rig = the same intrinsics with radtan coefficients fitted to the real
//        equidistant lens (field of view alike, within ~7 px at the corners); equidistant on the DSEC
//        rig is rejected (its layout stores radtan only).
// right_rotation_deg: an extra rotation (x, y, z rotation vector, degrees) of the raw right camera
//        about its own centre. It is part of the written calibration, and the rig is rectified anew
//        (make_rectified_rig with the dataset's K_rect), so a reader's rectification absorbs it.
struct RigOptions {
  RigKind kind = RigKind::Mvsec;
  RigLens lens = RigLens::Dataset;
  std::vector<double> right_rotation_deg{0.0, 0.0, 0.0};
  int width_px = 120;
  int height_px = 90;
  double focal_px = 100.0;
  double baseline_m = 0.1;
  bool operator==(const RigOptions&) const = default;
};

template <class V>
void visit_fields(V& v, RigOptions& r) {
  v.enumeration("kind", r.kind, kRigKindNames, "stereo rig: mvsec, dsec (real calibrations) or pinhole");
  v.enumeration("lens", r.lens, kRigLensNames,
                "mvsec/dsec lens model: dataset (the real one), equidistant (mvsec only), radtan");
  v.field("right_rotation_deg", r.right_rotation_deg,
          "extra rotation of the raw right camera (rotation vector x, y, z in degrees)",
          config::Constraint<std::vector<double>>{[](const std::vector<double>& rot) {
                                                    if (rot.size() != 3) return false;
                                                    for (double x : rot) {
                                                      if (!(x >= -5.0 && x <= 5.0)) return false;
                                                    }
                                                    return true;
                                                  },
                                                  "three numbers, each in [-5, 5]"});
  v.field("width_px", r.width_px, "pinhole: sensor width", config::in_range(8, 4096));
  v.field("height_px", r.height_px, "pinhole: sensor height", config::in_range(8, 4096));
  v.field("focal_px", r.focal_px, "pinhole: focal length [px]", config::greater_than(1.0));
  v.field("baseline_m", r.baseline_m, "pinhole: baseline [m]", config::greater_than(0.0));
}

// ---------------------------------------------------------------------------------------------
// Per pixel: an event whenever the log intensity moves by the pixel's contrast threshold from the
// level of its last event (several per render step for large changes), with timestamps linearly
// interpolated between the two renders. Thresholds are drawn per pixel and polarity (normal, clamped
// at min_threshold). Events within refractory_us of the pixel's previous event are dropped (the
// reference level still moves). Background noise: Poisson per pixel; hot pixels: a few pixels firing
// at hot_pixel_rate_hz.
struct EventModelOptions {
  double threshold_pos = 0.25;
  double threshold_neg = 0.25;
  double threshold_sigma = 0.03;
  double min_threshold = 0.05;
  std::int64_t refractory_us = 100;
  double noise_rate_hz = 0.1;  // per pixel
  int num_hot_pixels = 4;
  double hot_pixel_rate_hz = 50.0;
  double right_threshold_scale = 1.0;  // right camera: thresholds (and their sigma) times this
  double max_motion_px = 0.5;          // adaptive render step: max image motion between renders
  std::int64_t min_step_us = 20;
  std::int64_t max_step_us = 5'000;
  bool operator==(const EventModelOptions&) const = default;
};

template <class V>
void visit_fields(V& v, EventModelOptions& e) {
  v.field("threshold_pos", e.threshold_pos, "mean ON contrast threshold (log units)", config::greater_than(0.0));
  v.field("threshold_neg", e.threshold_neg, "mean OFF contrast threshold (log units)", config::greater_than(0.0));
  v.field("threshold_sigma", e.threshold_sigma, "per-pixel threshold standard deviation", config::at_least(0.0));
  v.field("min_threshold", e.min_threshold, "lower clamp of the thresholds", config::greater_than(0.001));
  v.field("refractory_us", e.refractory_us, "refractory period [µs]", config::at_least<std::int64_t>(0));
  v.field("noise_rate_hz", e.noise_rate_hz, "background noise rate per pixel [Hz]", config::at_least(0.0));
  v.field("num_hot_pixels", e.num_hot_pixels, "hot pixels per camera", config::in_range(0, 10000));
  v.field("hot_pixel_rate_hz", e.hot_pixel_rate_hz, "event rate of a hot pixel [Hz]", config::at_least(0.0));
  v.field("right_threshold_scale", e.right_threshold_scale,
          "right camera's contrast thresholds and their sigma relative to the left's (mismatch)",
          config::in_range(0.5, 2.0));
  v.field("max_motion_px", e.max_motion_px, "max image motion between render steps [px]", config::in_range(0.01, 5.0));
  v.field("min_step_us", e.min_step_us, "smallest render step [µs]", config::at_least<std::int64_t>(1));
  v.field("max_step_us", e.max_step_us, "largest render step [µs]", config::at_least<std::int64_t>(1));
}

// ---------------------------------------------------------------------------------------------
// Everything one simulation needs besides the seed and the output layout.
struct SimOptions {
  SceneOptions scene;
  TrajectoryOptions trajectory;
  RigOptions rig;
  EventModelOptions events;
  double duration_s = 2.0;
  double gt_rate_hz = 100.0;
  bool operator==(const SimOptions&) const = default;
};

template <class V>
void visit_fields(V& v, SimOptions& o) {
  v.object("scene", o.scene, "what the cameras see");
  v.object("trajectory", o.trajectory, "motion of the raw left camera");
  v.object("rig", o.rig, "the stereo pair");
  v.object("events", o.events, "the event model");
  v.field("duration_s", o.duration_s, "simulated duration [s]", config::in_range(0.001, 3600.0));
  v.field("gt_rate_hz", o.gt_rate_hz, "rate of the written ground-truth poses [Hz]", config::in_range(100.0, 10000.0));
}

}  // namespace esvo::sim
