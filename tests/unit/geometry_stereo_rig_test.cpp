// Geometry: stereo rectification. make_rectified_rig gives R_rect_right R_right_left R_rect_leftᵀ = I,
// rectified rows aligned (a point lands on the same row in both views, disparity = f b / z) and the
// rectified camera model agrees with rectify_point; RectificationLut raw→rect→raw is consistent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/geometry/stereo_rig.hpp"

namespace esvo {
namespace {

// MVSEC indoor_flying DAVIS pair (equidistant) and the DSEC zurich_city_04 event pair (radtan):
// real intrinsics, distortion and extrinsics T_cn_cnm1 (right <- left).
CameraModel mvsec_left() {
  return {{346, 260},
          {226.38018519795807, 226.15002947047415, 173.6470807871759, 133.73271487507847},
          DistortionModel::Equidistant,
          {-0.048031442223833355, 0.011330957517194437, -0.055378166304281135, 0.021500973881459395}};
}
CameraModel mvsec_right() {
  return {{346, 260},
          {226.0181418548734, 225.7869434267677, 174.5433576736815, 124.21627572590607},
          DistortionModel::Equidistant,
          {-0.04846669832871334, 0.010092844338123635, -0.04293073765014637, 0.005194706897326005}};
}
SE3 mvsec_T_right_left() {
  Mat4 T;
  T << 0.9999285439274112, 0.011088072985503046, -0.004467849222081981, -0.09988137641750752,   //
      -0.011042817783611191, 0.9998887260774646, 0.01002953830336461, -0.0003927067773089277,   //
      0.004578560319692358, -0.009979483987103495, 0.9999397215256256, 1.8880107752680777e-06,  //
      0.0, 0.0, 0.0, 1.0;
  return SE3::from_matrix(T, 1e-6);
}
CameraModel dsec_left() {
  return {{640, 480},
          {553.4686750102932, 553.3994078799127, 346.65339162053317, 216.52092103243012},
          DistortionModel::RadTan,
          {-0.09356476362537607, 0.19445779814646236, 7.642434980998821e-05, 0.0019563864604273664}};
}
CameraModel dsec_right() {
  return {{640, 480},
          {552.1819422959984, 551.4454720096484, 336.87432177064744, 226.32630571403274},
          DistortionModel::RadTan,
          {-0.09493681546997375, 0.2021148065491477, 0.0005821287651820125, 0.0014552921745527136}};
}
// A synthetic right-of-left pair with a few degrees of relative rotation and a 0.6 m baseline.
SE3 dsec_like_T_right_left() { return SE3(SO3::exp(Vec3(0.02, -0.04, 0.015)), Vec3(-0.6, 0.01, -0.02)); }

struct RigCase {
  const char* name;
  StereoRig rig;
};

std::vector<RigCase> rigs() {
  return {
      {"mvsec", make_rectified_rig(mvsec_left(), mvsec_right(), mvsec_T_right_left(),
                                   {199.653, 199.653, 177.43, 126.81}, {346, 260})},
      {"dsec", make_rectified_rig(dsec_left(), dsec_right(), dsec_like_T_right_left(),
                                  {569.287, 569.287, 336.27, 222.29}, {640, 480})},
  };
}

TEST(StereoRig, RectificationRotationsAreConsistent) {
  for (const auto& [name, rig] : rigs()) {
    const Mat3 E =
        rig.R_rect_right.matrix() * rig.T_right_left.rotation_matrix() * rig.R_rect_left.matrix().transpose();
    EXPECT_LT((E - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-12) << name;
    EXPECT_LT(rig.rectification_error(), 1e-12) << name;
    EXPECT_NEAR(rig.baseline_m, rig.T_right_left.translation().norm(), 1e-12) << name;
    // The right camera centre sits at +baseline on the rectified left x axis.
    const Vec3 c_right_in_left = rig.T_right_left.inverse().translation();
    const Vec3 c_rect = rig.R_rect_left * c_right_in_left;
    EXPECT_LT((c_rect - Vec3(rig.baseline_m, 0, 0)).norm(), 1e-12) << name << ": " << c_rect.transpose();
    // Both rectified frames differ only by that translation.
    for (const Vec3& p_left : {Vec3(0.1, 0.2, 2.0), Vec3(-1.0, 0.5, 10.0)}) {
      const Vec3 p_rect_left = rig.R_rect_left * p_left;
      const Vec3 p_rect_right = rig.R_rect_right * (rig.T_right_left * p_left);
      EXPECT_LT((p_rect_right - (p_rect_left - Vec3(rig.baseline_m, 0, 0))).norm(), 1e-12) << name;
    }
  }
}

// The official MVSEC rectification passes the same consistency check (to its printed precision).
TEST(StereoRig, OfficialMvsecRectificationIsConsistent) {
  Mat3 R0, R1;
  R0 << 0.999877311526236, 0.015019439766575743, -0.004447282784398257, -0.014996983873604017, 0.9998748347535599,
      0.005040367172759556, 0.004522429630305261, -0.004973052949604937, 0.9999774079320989;
  R1 << 0.9999922706537476, 0.003931701344419404, -1.890238450965101e-05, -0.003931746704476347, 0.9999797362744968,
      -0.005006836150689904, -7.83382948021244e-07, 0.0050068717705076754, 0.9999874655386736;
  StereoRig rig;
  rig.T_right_left = mvsec_T_right_left();
  rig.R_rect_left = SO3::from_matrix(R0, 1e-6);
  rig.R_rect_right = SO3::from_matrix(R1, 1e-6);
  EXPECT_LT(rig.rectification_error(), 1e-6);
  // And our own rectification of the same pair has the same baseline as the official P1: -P1[0,3]/P1[0,0].
  EXPECT_NEAR(rigs()[0].rig.baseline_m, 19.941771812941038 / 199.6530123165822, 1e-6);
}

// A 3D point seen by both raw cameras lands on the same rectified row, with disparity f b / z.
TEST(StereoRig, RectifiedRowsAreAligned) {
  for (const auto& [name, rig] : rigs()) {
    const RectifiedStereoCamera cam = RectifiedStereoCamera::from_rig(rig);
    Rng rng(3);
    int checked = 0;
    double worst_row = 0.0, worst_disp = 0.0, worst_model = 0.0, worst_tri = 0.0;
    for (int k = 0; k < 400; ++k) {
      const double z = 1.0 / rng.uniform(1.0 / 40.0, 1.0 / 0.8);
      const Vec3 p_left(rng.uniform(-0.5, 0.5) * z, rng.uniform(-0.4, 0.4) * z, z);
      const auto px_l = rig.left.project(p_left);
      const auto px_r = rig.right.project(rig.T_right_left * p_left);
      if (!px_l || !px_r || !rig.left.in_image(*px_l) || !rig.right.in_image(*px_r)) continue;
      const auto rl = rectify_point(rig.left, rig.R_rect_left, rig.K_rect, *px_l);
      const auto rr = rectify_point(rig.right, rig.R_rect_right, rig.K_rect, *px_r);
      ASSERT_TRUE(rl && rr);
      const Vec3 p_rect = rig.R_rect_left * p_left;
      worst_row = std::max(worst_row, std::abs(rl->y() - rr->y()));
      worst_disp = std::max(worst_disp, std::abs((rl->x() - rr->x()) - cam.f * cam.baseline_m / p_rect.z()));
      worst_model =
          std::max({worst_model, (cam.project_left(p_rect) - *rl).norm(), (cam.project_right(p_rect) - *rr).norm()});
      // Triangulating the rectified pair gives the point back.
      worst_tri = std::max(worst_tri, (cam.triangulate(*rl, rl->x() - rr->x()) - p_rect).norm() / z);
      ++checked;
    }
    EXPECT_GT(checked, 200) << name;
    EXPECT_LT(worst_row, 1e-6) << name;
    EXPECT_LT(worst_disp, 1e-6) << name;
    EXPECT_LT(worst_model, 1e-6) << name;
    EXPECT_LT(worst_tri, 1e-9) << name << ": relative triangulation error";
  }
}

TEST(StereoRig, RejectsZeroBaseline) {
  EXPECT_THROW((void)make_rectified_rig(mvsec_left(), mvsec_right(), SE3(), {200, 200, 170, 130}, {346, 260}), Error);
}

// raw → rect through the table, then rect → raw through the model (and vice versa) come back.
TEST(RectificationLut, RawRectRawConsistency) {
  for (const auto& [name, rig] : rigs()) {
    for (const bool left : {true, false}) {
      const CameraModel& raw = left ? rig.left : rig.right;
      const SO3& R = left ? rig.R_rect_left : rig.R_rect_right;
      const RectificationLut lut(raw, R, rig.K_rect, rig.rect_size);
      EXPECT_EQ(lut.raw_size(), raw.size());
      EXPECT_EQ(lut.rect_size(), rig.rect_size);
      // Forward table: each raw pixel's rectified position maps back onto the raw pixel.
      double worst_fwd = 0.0;
      int nan_fwd = 0;
      const SO3 R_inv = R.inverse();
      for (int y = 0; y < raw.size().height_px; y += 3) {
        for (int x = 0; x < raw.size().width_px; x += 3) {
          const float u = lut.raw_to_rect_x(x, y), v = lut.raw_to_rect_y(x, y);
          if (std::isnan(u) || std::isnan(v)) {
            ++nan_fwd;
            continue;
          }
          const Vec3 ray((u - rig.K_rect.cx) / rig.K_rect.fx, (v - rig.K_rect.cy) / rig.K_rect.fy, 1.0);
          const auto back = raw.project(R_inv * ray);
          ASSERT_TRUE(back.has_value());
          worst_fwd = std::max(worst_fwd, (*back - Vec2(x, y)).norm());
        }
      }
      EXPECT_EQ(nan_fwd, 0) << name;
      // Float storage: ~3e-5 px at a few hundred pixels.
      EXPECT_LT(worst_fwd, 2e-4) << name << (left ? " left" : " right");
      // Inverse table: each rectified pixel's raw position rectifies back onto the rectified pixel.
      double worst_inv = 0.0;
      int valid_inv = 0;
      for (int v = 0; v < rig.rect_size.height_px; v += 3) {
        for (int u = 0; u < rig.rect_size.width_px; u += 3) {
          const float x = lut.rect_to_raw_x(u, v), y = lut.rect_to_raw_y(u, v);
          if (std::isnan(x) || std::isnan(y)) continue;
          const auto back = rectify_point(raw, R, rig.K_rect, Vec2(x, y));
          if (!back) continue;  // far outside the sensor the undistortion may not converge
          if (raw.in_image(Vec2(x, y))) {
            worst_inv = std::max(worst_inv, (*back - Vec2(u, v)).norm());
            ++valid_inv;
          }
        }
      }
      EXPECT_GT(valid_inv, 1000) << name;
      EXPECT_LT(worst_inv, 2e-4) << name << (left ? " left" : " right");
      // The table agrees with rectify_point.
      const auto p = rectify_point(raw, R, rig.K_rect, Vec2(17, 23));
      ASSERT_TRUE(p.has_value());
      EXPECT_NEAR(lut.raw_to_rect_x(17, 23), p->x(), 1e-4);
      EXPECT_NEAR(lut.raw_to_rect_y(17, 23), p->y(), 1e-4);
    }
  }
}

TEST(RectificationLut, ForwardMapMustMatchTheSensor) {
  const auto rig = rigs()[0].rig;
  EXPECT_THROW((void)RectificationLut::with_forward_map(rig.left, rig.R_rect_left, rig.K_rect, rig.rect_size,
                                                        std::vector<float>(10), std::vector<float>(10)),
               Error);
  const auto n = static_cast<std::size_t>(346 * 260);
  const RectificationLut lut = RectificationLut::with_forward_map(
      rig.left, rig.R_rect_left, rig.K_rect, rig.rect_size, std::vector<float>(n, 1.5f), std::vector<float>(n, 2.5f));
  EXPECT_EQ(lut.raw_to_rect_x(5, 7), 1.5f);
  EXPECT_EQ(lut.raw_to_rect_y(5, 7), 2.5f);
}

}  // namespace
}  // namespace esvo
