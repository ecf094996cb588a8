// The simulator's variation options (lens, rotated right camera, threshold mismatch, turn radius) and
// the seed-drawn presets mvsec_varied / dsec_varied.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iostream>

#include "esvo/common/error.hpp"
#include "esvo/sim/generate.hpp"
#include "esvo/sim/presets.hpp"
#include "esvo/sim/simulator.hpp"
#include "support/temp_dir.hpp"

namespace esvo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

double angle_deg(const Vec3& a, const Vec3& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

TEST(SimRig, RotatedRightCameraIsPartOfTheRigAndRectifiedAnew) {
  RigOptions o;
  const RigCalibration plain = make_rig(o);
  o.right_rotation_deg = {0.3, -0.2, 0.4};
  const RigCalibration rotated = make_rig(o);
  // The right camera turned about its own centre by |(0.3, -0.2, 0.4)| deg; the left one did not move.
  const SO3 delta = rotated.rig.T_right_left.so3() * plain.rig.T_right_left.so3().inverse();
  EXPECT_NEAR(delta.log().norm() * 180.0 / kPi, std::sqrt(0.09 + 0.04 + 0.16), 1e-9);
  const Vec3 c_plain = plain.rig.T_right_left.inverse().translation();
  const Vec3 c_rot = rotated.rig.T_right_left.inverse().translation();
  EXPECT_LT((c_plain - c_rot).norm(), 1e-12);
  // The rectification absorbs it: consistent, same K_rect and baseline as the dataset's.
  EXPECT_LT(rotated.rig.rectification_error(), 1e-9);
  EXPECT_GT((rotated.rig.R_rect_right.matrix() - plain.rig.R_rect_right.matrix()).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_EQ(rotated.rig.K_rect.fx, plain.rig.K_rect.fx);
  EXPECT_NEAR(rotated.rig.baseline_m, plain.rig.baseline_m, 1e-9);
}

TEST(SimRig, RotatedRightCameraIsWrittenIntoTheCalibration) {
  SimOptions o = preset_options("tiny_mvsec", 0.05, 0);
  o.rig.right_rotation_deg = {0.0, 0.5, 0.0};
  test::TempDir tmp("sim_rotated");
  GenerateRequest req;
  req.preset = "tiny_mvsec";
  req.options = o;
  req.output_dir = tmp.path();
  req.name = "seq";
  (void)generate_sequence(req);
  const YAML::Node y = YAML::LoadFile((tmp / "camchain-imucam-seq.yaml").string());
  Mat4 T = Mat4::Identity();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = y["cam1"]["T_cn_cnm1"][r][c].as<double>();
  }
  const RigCalibration plain = make_rig(RigOptions{});
  const Mat3 delta = T.topLeftCorner<3, 3>() * plain.rig.T_right_left.rotation_matrix().transpose();
  EXPECT_NEAR(SO3::from_matrix(delta, 1e-6).log().y() * 180.0 / kPi, 0.5, 1e-6);
}

TEST(SimRig, MvsecRadtanLensKeepsTheFieldOfView) {
  RigOptions o;
  const RigCalibration equi = make_rig(o);
  o.lens = RigLens::RadTan;
  const RigCalibration radtan = make_rig(o);
  EXPECT_EQ(radtan.rig.left.distortion(), DistortionModel::RadTan);
  EXPECT_EQ(radtan.rig.right.distortion(), DistortionModel::RadTan);
  for (const Vec2& px : {Vec2(0, 0), Vec2(345, 0), Vec2(0, 259), Vec2(345, 259), Vec2(173, 0), Vec2(0, 130)}) {
    const auto a = equi.rig.left.unproject(px);
    const auto b = radtan.rig.left.unproject(px);
    ASSERT_TRUE(a && b) << px.transpose();
    EXPECT_LT(angle_deg(*a, *b), 2.0) << px.transpose();
    // The radtan model round-trips at the corners.
    const auto back = radtan.rig.left.project(*b);
    ASSERT_TRUE(back);
    EXPECT_LT((*back - px).norm(), 1e-3) << px.transpose();
  }
}

TEST(SimRig, LensesTheLayoutCannotHoldAreConfigErrors) {
  RigOptions o;
  o.kind = RigKind::Dsec;
  o.lens = RigLens::Equidistant;
  EXPECT_THROW((void)make_rig(o), ConfigError);
  o.kind = RigKind::Pinhole;
  o.lens = RigLens::RadTan;
  EXPECT_THROW((void)make_rig(o), ConfigError);
  o.lens = RigLens::Dataset;
  o.right_rotation_deg = {1.0, 2.0};
  EXPECT_THROW((void)make_rig(o), ConfigError);
}

TEST(SimEvents, RightThresholdScaleChangesOnlyTheRightCameraRate) {
  auto counts = [](double scale) {
    SimOptions o = preset_options("unit_square", 0.6, 0);
    o.events.right_threshold_scale = scale;
    Simulator sim(o, 5);
    MemorySink sink;
    (void)sim.run(sink);
    return std::pair<double, double>(static_cast<double>(sink.left().size()), static_cast<double>(sink.right().size()));
  };
  const auto [l1, r1] = counts(1.0);
  const auto [l2, r2] = counts(1.3);
  ASSERT_GT(l1, 1000.0);
  EXPECT_EQ(l1, l2);         // the left camera is untouched
  EXPECT_LT(r2, 0.85 * r1);  // higher thresholds: fewer events (~1/1.3 for sharp edges)
  EXPECT_GT(r2, 0.6 * r1);
}

TEST(SimTrajectory, TurnRadiusSetsTheCarsPeakYawRate) {
  auto peak_yaw_degps = [](double radius_min, double speed) {
    SimOptions o = preset_options("dsec_driving", 40.0, 0);
    o.trajectory.speed_mps = speed;
    o.trajectory.speed_variation = 0.0;
    o.scene.turn_radius_min_m = radius_min;
    o.scene.turn_radius_spread_m = 0.0;
    o.scene.turn_spacing_m = 60.0;
    Simulator sim(o, 3);
    double peak = 0.0;
    for (std::int64_t t = 0; t <= 40'000'000; t += 20'000) {
      peak = std::max(peak, std::abs(sim.trajectory().twist(t).tail<3>().norm()));
    }
    return peak * 180.0 / kPi;
  };
  // Peak yaw rate ~ 1.875 v / R (plus the small sway and tilt): 20 m/s on 72 m radius turns is ~30 deg/s.
  const double sharp = peak_yaw_degps(20.0, 10.0);
  const double wide = peak_yaw_degps(72.0, 20.0);
  EXPECT_GT(sharp, 40.0);
  EXPECT_GT(wide, 22.0);
  EXPECT_LT(wide, 36.0);
}

TEST(SimPresets, VariedPresetsAreDrawnFromTheSeedWithinTheirRanges) {
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const SimOptions m = preset_options("mvsec_varied", 20.0, seed);
    EXPECT_EQ(m, preset_options("mvsec_varied", 20.0, seed));
    EXPECT_GE(m.trajectory.num_hovers, 1);
    EXPECT_GE(m.trajectory.speed_mps, 0.3);
    EXPECT_LE(m.trajectory.speed_mps, 1.3);
    EXPECT_GE(m.events.noise_rate_hz, 0.05);
    EXPECT_LE(m.events.noise_rate_hz, 1.0);
    EXPECT_LE(m.events.num_hot_pixels, 50);
    EXPECT_GE(m.events.right_threshold_scale, 0.85);
    EXPECT_LE(m.events.right_threshold_scale, 1.15);
    const double rot =
        Vec3(m.rig.right_rotation_deg[0], m.rig.right_rotation_deg[1], m.rig.right_rotation_deg[2]).norm();
    EXPECT_LE(rot, 0.5 + 1e-12);
    const SimOptions d = preset_options("dsec_varied", 10.0, seed);
    EXPECT_GE(d.trajectory.speed_mps, 5.0);
    EXPECT_LE(d.trajectory.speed_mps * (1.0 + d.trajectory.speed_variation), 20.0 + 1e-9);
    // Turn yaw rate 1.875 v / radius within 30 deg/s at the speed between the mean and the peak.
    EXPECT_LE(1.875 * d.trajectory.speed_mps * (1.0 + 0.5 * d.trajectory.speed_variation) / d.scene.turn_radius_min_m,
              30.0 * kPi / 180.0 + 1e-9);
  }
  EXPECT_NE(preset_options("mvsec_varied", 20.0, 1), preset_options("mvsec_varied", 20.0, 2));
  EXPECT_NE(preset_options("dsec_varied", 10.0, 1), preset_options("dsec_varied", 10.0, 2));
  // Both lens models occur.
  int radtan = 0;
  for (std::uint64_t seed = 4001; seed <= 4020; ++seed) {
    radtan += preset_options("mvsec_varied", 20.0, seed).rig.lens == RigLens::RadTan ? 1 : 0;
  }
  EXPECT_GT(radtan, 0);
  EXPECT_LT(radtan, 20);
}

// Peak speed [m/s] and angular rate [deg/s] of a trajectory, sampled every 10 ms.
std::pair<double, double> motion_peaks(const SimOptions& o) {
  Simulator sim(o, 1);
  double v = 0.0, w = 0.0;
  for (std::int64_t t = 0; t <= sim.duration_us(); t += 10'000) {
    const Vec6 xi = sim.trajectory().twist(t);
    v = std::max(v, xi.head<3>().norm());
    w = std::max(w, xi.tail<3>().norm() * 180.0 / kPi);
  }
  return {v, w};
}

TEST(SimPresets, VariedMotionPeaksReachButStayNearTheIssuesSpeeds) {
  // The MVSEC-like family reaches ~2 m/s and ~60 deg/s (twice the presets' speeds) without exceeding
  // them by much; the DSEC-like one 20 m/s and 30 deg/s turns.
  double v_max = 0.0, w_max = 0.0;
  for (std::uint64_t seed = 4001; seed <= 4020; ++seed) {
    const auto [v, w] = motion_peaks(preset_options("mvsec_varied", 20.0, seed));
    v_max = std::max(v_max, v);
    w_max = std::max(w_max, w);
  }
  EXPECT_GT(v_max, 1.5);
  EXPECT_LT(v_max, 2.6);
  EXPECT_GT(w_max, 40.0);
  EXPECT_LT(w_max, 70.0);
  double dv_max = 0.0, dw_max = 0.0;
  for (std::uint64_t seed = 4101; seed <= 4110; ++seed) {
    const auto [v, w] = motion_peaks(preset_options("dsec_varied", 10.0, seed));
    dv_max = std::max(dv_max, v);
    dw_max = std::max(dw_max, w);
  }
  EXPECT_GT(dv_max, 14.0);
  EXPECT_LT(dv_max, 21.0);
  EXPECT_GT(dw_max, 18.0);
  EXPECT_LT(dw_max, 36.0);
  std::cout << "mvsec_varied 4001-4020 peaks: " << v_max << " m/s, " << w_max
            << " deg/s; dsec_varied 4101-4110: " << dv_max << " m/s, " << dw_max << " deg/s\n";
}

TEST(SimPresets, TheV1PresetKeepsThePreCalibrationOptions) {
  const SimOptions v1 = preset_options("mvsec_indoor_flying_v1", 20.0, 0);
  EXPECT_EQ(v1.events.threshold_pos, 0.3);
  EXPECT_EQ(v1.scene.texture_fill, 0.5);
  EXPECT_EQ(v1.scene.texture_contrast, 0.3);
  EXPECT_EQ(preset_format("mvsec_indoor_flying_v1"), OutputFormat::Mvsec);
  EXPECT_EQ(preset_format("dsec_varied"), OutputFormat::Dsec);
  // The calibrated preset differs only in what sets its event rate.
  SimOptions cal = preset_options("mvsec_indoor_flying", 20.0, 0);
  EXPECT_NE(cal, v1);
  cal.events = v1.events;
  cal.scene.texture_fill = v1.scene.texture_fill;
  cal.scene.texture_contrast = v1.scene.texture_contrast;
  EXPECT_EQ(cal, v1);
}

}  // namespace
}  // namespace esvo::sim
