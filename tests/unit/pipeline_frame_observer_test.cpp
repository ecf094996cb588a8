// Pipeline: project_reference, the projection behind the debug pictures' predicted and estimated
// flow, agrees with the estimation's stereo reprojection model.
#include <gtest/gtest.h>

#include "esvo/estimation/stereo_reprojection.hpp"
#include "esvo/pipeline/frame_observer.hpp"

namespace esvo::pipeline {
namespace {

const RectifiedStereoCamera kCamera{200.0, 170.0, 130.0, 0.1};

TEST(ProjectReference, IdentityKeepsThePositionAndMotionMovesItAsTheEstimationPredicts) {
  const StereoPair f{Vec2(100.0, 80.0), Vec2(90.0, 80.0)};  // disparity 10 px: z = 2 m
  const auto same = project_reference(f, kCamera, SE3());
  ASSERT_TRUE(same.has_value());
  EXPECT_NEAR((*same - f.left).norm(), 0.0, 1e-9);

  // The camera moved 0.2 m to the right: the point moves left by f * 0.2 / z = 20 px.
  const auto moved = project_reference(f, kCamera, SE3(SO3(), Vec3(-0.2, 0.0, 0.0)));
  ASSERT_TRUE(moved.has_value());
  EXPECT_NEAR(moved->x(), 80.0, 1e-9);
  EXPECT_NEAR(moved->y(), 80.0, 1e-9);

  // A general motion: the stereo residual of a quad observed exactly there is zero on the left.
  const SE3 T = SE3::exp((Vec6() << 0.03, -0.02, 0.05, 0.01, -0.02, 0.015).finished());
  const auto p = project_reference(f, kCamera, T);
  ASSERT_TRUE(p.has_value());
  QuadMatch q;
  q.prev_left = f.left;
  q.prev_right = f.right;
  const auto X = estimation::triangulate_quad(q, kCamera, estimation::TriangulationConfig{});
  ASSERT_TRUE(X.has_value());
  estimation::StereoPoint point;
  point.X_prev = *X;
  point.obs_cur << p->x(), p->y(), 0.0, 0.0;
  Vec4 r;
  ASSERT_TRUE(estimation::stereo_residual(kCamera, T, point, &r));
  EXPECT_NEAR(r(0), 0.0, 1e-9);
  EXPECT_NEAR(r(1), 0.0, 1e-9);
}

TEST(ProjectReference, NoProjectionWithoutPositiveDisparityOrBehindTheCamera) {
  EXPECT_FALSE(project_reference({Vec2(100.0, 80.0), Vec2(100.0, 80.0)}, kCamera, SE3()).has_value());
  EXPECT_FALSE(project_reference({Vec2(100.0, 80.0), Vec2(104.0, 80.0)}, kCamera, SE3()).has_value());
  // z = 2 m, then 3 m backwards.
  EXPECT_FALSE(
      project_reference({Vec2(100.0, 80.0), Vec2(90.0, 80.0)}, kCamera, SE3(SO3(), Vec3(0.0, 0.0, -3.0))).has_value());
}

}  // namespace
}  // namespace esvo::pipeline
