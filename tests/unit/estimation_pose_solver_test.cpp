// Estimation: triangulation, stereo reprojection residuals and their analytic Jacobians, Gauss-Newton
// on SE(3) (convergence basin, degenerate input).
#include <gmock/gmock.h>
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "esvo/estimation/pose_solver.hpp"
#include "esvo/estimation/stereo_reprojection.hpp"
#include "support/jacobian_check.hpp"
#include "support/se3_matchers.hpp"
#include "support/stereo_pose_problem.hpp"

namespace esvo::estimation {
namespace {

using test::SE3Near;

constexpr double kDeg = std::numbers::pi / 180.0;

const RectifiedStereoCamera kCamera{226.0, 172.5, 129.5, 0.1};

std::vector<StereoPoint> points_of(const test::PoseProblem& p) {
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
  return pts;
}

TEST(Triangulation, InvertsTheRectifiedProjection) {
  const Vec3 X(0.3, -0.2, 2.5);
  QuadMatch q;
  q.prev_left = kCamera.project_left(X);
  q.prev_right = kCamera.project_right(X);
  const auto back = triangulate_quad(q, kCamera, TriangulationConfig{});
  ASSERT_TRUE(back.has_value());
  EXPECT_LT((*back - X).norm(), 1e-12);
  EXPECT_NEAR(q.prev_left.x() - q.prev_right.x(), kCamera.f * kCamera.baseline_m / X.z(), 1e-12);
}

TEST(Triangulation, RejectsSmallNegativeAndNonFiniteDisparity) {
  const TriangulationConfig config{.min_disparity_px = 0.5};
  QuadMatch q;
  q.prev_left = {100.0, 50.0};
  for (const double d : {0.49, 0.0, -3.0}) {
    q.prev_right = {100.0 - d, 50.0};
    EXPECT_FALSE(triangulate_quad(q, kCamera, config).has_value()) << "d = " << d;
  }
  q.prev_right = {99.5, 50.0};
  EXPECT_TRUE(triangulate_quad(q, kCamera, config).has_value()) << "d = 0.5 is at the bound";
  q.cur_left = {std::numeric_limits<double>::quiet_NaN(), 3.0};
  EXPECT_FALSE(triangulate_quad(q, kCamera, config).has_value());
  q.cur_left = {1.0, 3.0};
  q.prev_left.y() = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(triangulate_quad(q, kCamera, config).has_value());
}

TEST(Triangulation, KeepsInputOrderAndQuadIndices) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(20, 0.0));
  std::vector<QuadMatch> quads = p.quads;
  quads[3].prev_right = quads[3].prev_left;  // d = 0
  quads[7].prev_left.x() = std::numeric_limits<double>::quiet_NaN();
  std::vector<StereoPoint> pts;
  triangulate_quads(quads, p.camera, TriangulationConfig{}, &pts);
  ASSERT_EQ(pts.size(), 18U);
  for (std::size_t i = 1; i < pts.size(); ++i) EXPECT_LT(pts[i - 1].quad_index, pts[i].quad_index);
  for (const StereoPoint& s : pts) {
    EXPECT_NE(s.quad_index, 3U);
    EXPECT_NE(s.quad_index, 7U);
    EXPECT_EQ(s.obs_cur, Vec4(quads[s.quad_index].cur_left.x(), quads[s.quad_index].cur_left.y(),
                              quads[s.quad_index].cur_right.x(), quads[s.quad_index].cur_right.y()));
  }
}

TEST(StereoResidual, ZeroAtTheTrueMotionWithoutNoise) {
  test::PoseProblemOptions o = test::dsec_like(30, 0.0);
  o.noise_px = 0.0;
  const test::PoseProblem p = test::make_pose_problem(o);
  for (const StereoPoint& s : points_of(p)) {
    Vec4 r;
    ASSERT_TRUE(stereo_residual(p.camera, p.T_cur_prev, s, &r));
    EXPECT_LT(r.cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(StereoResidual, RejectsPointsBehindTheCamera) {
  StereoPoint s;
  s.X_prev = {0.0, 0.0, 1.0};
  Vec4 r;
  EXPECT_FALSE(stereo_residual(kCamera, SE3(SO3(), Vec3(0.0, 0.0, -1.0)), s, &r));
  EXPECT_FALSE(stereo_residual(kCamera, SE3(SO3(), Vec3(0.0, 0.0, -2.0)), s, &r));
  EXPECT_TRUE(stereo_residual(kCamera, SE3(SO3(), Vec3(0.0, 0.0, -0.5)), s, &r));
}

// Analytic dr/dδ for T ← exp(δ) T against central differences, over points near and far, on and off
// the optical axis, and motions from identity to large rotations.
TEST(StereoResidual, AnalyticJacobianMatchesNumeric) {
  Rng rng(7);
  const std::vector<SE3> motions = {
      SE3(),
      SE3::exp((Vec6() << 0.1, -0.05, 0.2, 0.02, 0.03, -0.01).finished()),
      SE3::exp((Vec6() << -1.0, 0.5, 2.0, 0.8, -1.2, 0.4).finished()),
      SE3(SO3::exp(Vec3(0.0, 3.0, 0.0)), Vec3(0.0, 0.0, 10.0)),
  };
  const RectifiedStereoCamera cams[] = {kCamera, {568.0, 320.0, 240.0, 0.6}};
  int checked = 0;
  for (const auto& cam : cams) {
    for (const SE3& T : motions) {
      for (int k = 0; k < 25; ++k) {
        StereoPoint s;
        const Vec3 X_cur(rng.uniform(-3.0, 3.0), rng.uniform(-2.0, 2.0), rng.uniform(0.5, 30.0));
        s.X_prev = T.inverse() * X_cur;
        s.obs_cur = Vec4(rng.uniform(0, 640), rng.uniform(0, 480), rng.uniform(0, 640), rng.uniform(0, 480));
        Vec4 r;
        Mat46 J;
        if (!stereo_residual(cam, T, s, &r, &J)) continue;
        const auto f = [&](const Vec6& d) {
          Vec4 out;
          const bool ok = stereo_residual(cam, SE3::exp(d) * T, s, &out);
          if (!ok) out.setConstant(std::numeric_limits<double>::quiet_NaN());
          return out;
        };
        // Numeric differences at h = 1e-6 have relative accuracy ~1e-8 here; 1e-5 leaves margin.
        EXPECT_TRUE(test::expect_jacobian_near(f, Vec6::Zero().eval(), J, 1e-5)) << "point " << s.X_prev.transpose();
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 150);
}

// The solver's specialised accumulation equals Σ JᵀJ, -Σ Jᵀr of the (numerically checked) residual.
TEST(PoseSolver, NormalEquationsMatchTheResidualJacobians) {
  for (const bool dsec : {false, true}) {
    const test::PoseProblem p = test::make_pose_problem(dsec ? test::dsec_like(40, 0.3) : test::mvsec_like(40, 0.3));
    const std::vector<StereoPoint> pts = points_of(p);
    for (const SE3& T : {SE3(), p.T_cur_prev, SE3::exp((Vec6() << 0.1, 0.05, -0.1, 0.05, -0.03, 0.02).finished())}) {
      Mat6 H_ref = Mat6::Zero();
      Vec6 b_ref = Vec6::Zero();
      double cost_ref = 0.0;
      for (const StereoPoint& s : pts) {
        Vec4 r;
        Mat46 J;
        ASSERT_TRUE(stereo_residual(p.camera, T, s, &r, &J));
        H_ref += J.transpose() * J;
        b_ref -= J.transpose() * r;
        cost_ref += r.squaredNorm();
      }
      Mat6 H;
      Vec6 b;
      const double cost = normal_equations(pts, p.camera, T, &H, &b);
      EXPECT_NEAR(cost, cost_ref, 1e-12 * cost_ref);
      EXPECT_LT((H - H_ref).cwiseAbs().maxCoeff(), 1e-12 * H_ref.cwiseAbs().maxCoeff());
      EXPECT_LT((b - b_ref).cwiseAbs().maxCoeff(), 1e-12 * b_ref.cwiseAbs().maxCoeff());
      EXPECT_EQ(H, H.transpose());
    }
  }
}

TEST(JacobianCheck, FailsOnAWrongJacobian) {
  const auto f = [](const Vec2& x) { return Vec2(x(0) * x(1), std::sin(x(0))); };
  Mat2 J_right;
  J_right << 2.0, 1.0, std::cos(1.0), 0.0;
  const Vec2 x(1.0, 2.0);
  EXPECT_TRUE(test::expect_jacobian_near(f, x, J_right, 1e-8));
  Mat2 J_wrong = J_right;
  J_wrong(1, 0) += 1e-3;
  EXPECT_NONFATAL_FAILURE(test::expect_jacobian_near(f, x, J_wrong, 1e-6), "differs from the numeric one");
}

// Gauss-Newton converges to the true motion from starts 5° and 10 cm off in several directions.
TEST(PoseSolver, ConvergesFromPerturbedStarts) {
  for (const bool dsec : {false, true}) {
    test::PoseProblemOptions o = dsec ? test::dsec_like(60, 0.0) : test::mvsec_like(60, 0.0);
    o.noise_px = 0.0;
    const test::PoseProblem p = test::make_pose_problem(o);
    const std::vector<StereoPoint> pts = points_of(p);
    Rng rng(11);
    for (int k = 0; k < 12; ++k) {
      Vec3 axis(rng.normal(), rng.normal(), rng.normal());
      Vec3 dir(rng.normal(), rng.normal(), rng.normal());
      const double angle = (k % 2 == 0 ? 5.0 : 10.0) * kDeg * (k < 6 ? 1.0 : 0.5);
      const SE3 start = SE3(SO3::exp(angle * axis.normalized()), 0.1 * dir.normalized()) * p.T_cur_prev;
      const SolverResult res = solve_pose(pts, p.camera, start, 30, 1e-10);
      ASSERT_TRUE(res.ok()) << "start " << k;
      EXPECT_THAT(res.T_cur_prev, SE3Near(p.T_cur_prev, 1e-7, 1e-8)) << "start " << k << (dsec ? " dsec" : " mvsec");
      EXPECT_LT(res.cost, 1e-12);
      EXPECT_LT(res.iterations, 30U);
    }
  }
}

// With noise, the minimum does not depend on where Gauss-Newton starts, and the cost decreases.
TEST(PoseSolver, NoisyMinimumIndependentOfStart) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(80, 0.0));
  const std::vector<StereoPoint> pts = points_of(p);
  const SolverResult from_truth = solve_pose(pts, p.camera, p.T_cur_prev, 30, 1e-12);
  const SolverResult from_identity = solve_pose(pts, p.camera, SE3(), 30, 1e-12);
  ASSERT_TRUE(from_truth.ok());
  ASSERT_TRUE(from_identity.ok());
  EXPECT_THAT(from_identity.T_cur_prev, SE3Near(from_truth.T_cur_prev, 1e-8, 1e-9));
  EXPECT_LE(from_truth.cost, reprojection_cost(pts, p.camera, p.T_cur_prev));
  EXPECT_NEAR(from_identity.cost, from_truth.cost, 1e-9 * from_truth.cost);
}

TEST(PoseSolver, FailsOnTooFewPoints) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(10, 0.0));
  std::vector<StereoPoint> pts = points_of(p);
  pts.resize(2);
  const SE3 start = SE3::exp((Vec6() << 0.1, 0, 0, 0, 0.1, 0).finished());
  const SolverResult res = solve_pose(pts, p.camera, start, 20, 1e-10);
  EXPECT_EQ(res.status, SolverStatus::Failed);
  EXPECT_THAT(res.T_cur_prev, SE3Near(start, 0.0, 0.0));
  EXPECT_EQ(solve_pose({}, p.camera, start, 20, 1e-10).status, SolverStatus::Failed);
}

// Points on one 3D line: the rotation about that line is unobservable, H is singular.
TEST(PoseSolver, FailsOnCollinearPoints) {
  const SE3 T_true = test::mvsec_like(1, 0.0).T_cur_prev;
  std::vector<StereoPoint> pts;
  for (int i = 0; i < 12; ++i) {
    StereoPoint s;
    s.X_prev = Vec3(-0.5, 0.2, 2.0) + 0.1 * i * Vec3(1.0, 0.3, 0.5);
    const Vec3 c = T_true * s.X_prev;
    const Vec2 l = kCamera.project_left(c), r = kCamera.project_right(c);
    s.obs_cur = Vec4(l.x(), l.y(), r.x(), r.y());
    pts.push_back(s);
  }
  const SolverResult res = solve_pose(pts, kCamera, SE3(), 20, 1e-10);
  EXPECT_EQ(res.status, SolverStatus::Failed);
  EXPECT_TRUE(test::is_finite_pose(res.T_cur_prev));
}

TEST(PoseSolver, NonFiniteStartFailsWithAFinitePose) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(10, 0.0));
  SE3 start;
  start.translation().x() = std::numeric_limits<double>::quiet_NaN();
  const SolverResult res = solve_pose(points_of(p), p.camera, start, 20, 1e-10);
  EXPECT_EQ(res.status, SolverStatus::Failed);
  EXPECT_TRUE(test::is_finite_pose(res.T_cur_prev));
}

// ---- Joint (two-view bundle adjustment) refinement ----

// The joint cost of (T, X): all four observations of every point (pose_solver.hpp).
double joint_cost_of(const std::vector<StereoPoint>& pts, const RectifiedStereoCamera& cam, const SE3& T,
                     const std::vector<Vec3>& X) {
  double c = 0.0;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 p = T * X[i];
    const Vec4 prev(cam.project_left(X[i]).x(), cam.project_left(X[i]).y(), cam.project_right(X[i]).x(),
                    cam.project_right(X[i]).y());
    const Vec4 cur(cam.project_left(p).x(), cam.project_left(p).y(), cam.project_right(p).x(),
                   cam.project_right(p).y());
    c += (pts[i].obs_prev - prev).squaredNorm() + (pts[i].obs_cur - cur).squaredNorm();
  }
  return c;
}

TEST(JointRefinement, RecoversMotionAndPointsWithoutNoise) {
  for (const bool dsec : {false, true}) {
    test::PoseProblemOptions o = dsec ? test::dsec_like(40, 0.0) : test::mvsec_like(40, 0.0);
    o.noise_px = 0.0;
    const test::PoseProblem p = test::make_pose_problem(o);
    const std::vector<StereoPoint> pts = points_of(p);
    const SE3 start = SE3(SO3::exp(Vec3(0.03, -0.02, 0.01)), Vec3(0.02, 0.01, -0.03)) * p.T_cur_prev;
    std::vector<Vec3> X;
    const SolverResult res = refine_joint(pts, p.camera, start, 30, 1e-10, &X);
    ASSERT_TRUE(res.ok());
    EXPECT_THAT(res.T_cur_prev, SE3Near(p.T_cur_prev, 1e-7, 1e-8)) << (dsec ? "dsec" : "mvsec");
    EXPECT_LT(res.cost, 1e-12);
    ASSERT_EQ(X.size(), pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) EXPECT_LT((X[i] - pts[i].X_prev).norm(), 1e-7 * pts[i].X_prev.norm());
  }
}

// With noise on all four views, the result is a stationary point of the joint cost (numeric
// gradient in the motion and in every point vanishes) and costs no more than the motion-only fit
// with the points where the previous stereo pair put them (a feasible point of the same problem).
TEST(JointRefinement, ReachesAStationaryPointOfTheFullCost) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(30, 0.0));
  const std::vector<StereoPoint> pts = points_of(p);
  std::vector<Vec3> X;
  const SolverResult res = refine_joint(pts, p.camera, SE3(), 50, 1e-12, &X);
  ASSERT_TRUE(res.ok());
  EXPECT_NEAR(res.cost, joint_cost_of(pts, p.camera, res.T_cur_prev, X), 1e-9 * res.cost);
  std::vector<Vec3> X_fixed;
  for (const StereoPoint& s : pts) X_fixed.push_back(s.X_prev);
  const SolverResult motion_only = solve_pose(pts, p.camera, SE3(), 50, 1e-12);
  ASSERT_TRUE(motion_only.ok());
  EXPECT_LT(res.cost, joint_cost_of(pts, p.camera, motion_only.T_cur_prev, X_fixed));

  const double h = 1e-6;
  const double c0 = res.cost;
  double max_grad = 0.0;
  for (int k = 0; k < 6; ++k) {
    Vec6 d = Vec6::Zero();
    d(k) = h;
    const double cp = joint_cost_of(pts, p.camera, SE3::exp(d) * res.T_cur_prev, X);
    const double cm = joint_cost_of(pts, p.camera, SE3::exp(-d) * res.T_cur_prev, X);
    max_grad = std::max(max_grad, std::abs(cp - cm) / (2.0 * h));
  }
  for (std::size_t i = 0; i < X.size(); ++i) {
    for (int k = 0; k < 3; ++k) {
      std::vector<Vec3> Xp = X, Xm = X;
      Xp[i](k) += h;
      Xm[i](k) -= h;
      max_grad = std::max(max_grad, std::abs(joint_cost_of(pts, p.camera, res.T_cur_prev, Xp) -
                                             joint_cost_of(pts, p.camera, res.T_cur_prev, Xm)) /
                                        (2.0 * h));
    }
  }
  // The gradient of a cost of ~c0 px² at a stationary point is zero up to the numeric error; a
  // step of one thousandth of a pixel's worth in any variable already gives gradients ~c0 / 1e-3.
  EXPECT_LT(max_grad, 1e-3) << "cost " << c0;
}

// Errors in variables: holding the noisy previous depths fixed shrinks a sideways translation that a
// rotation can imitate (points at similar depths); refining the points with the motion does not.
TEST(JointRefinement, RemovesTheShrinkOfNoisyDisparities) {
  double ratio_motion = 0.0;
  double ratio_joint = 0.0;
  constexpr int kTrials = 40;
  const double tx = 0.05;
  for (int k = 0; k < kTrials; ++k) {
    test::PoseProblemOptions o = test::mvsec_like(80, 0.0);
    o.min_depth_m = 2.0;
    o.max_depth_m = 4.0;
    o.noise_px = 0.4;
    o.T_cur_prev = SE3(SO3::exp(Vec3(0.0, 0.01, 0.0)), Vec3(tx, 0.0, 0.0));
    o.seed = 100 + static_cast<std::uint64_t>(k);
    const test::PoseProblem p = test::make_pose_problem(o);
    const std::vector<StereoPoint> pts = points_of(p);
    const SolverResult motion_only = solve_pose(pts, p.camera, SE3(), 50, 1e-12);
    const SolverResult joint = refine_joint(pts, p.camera, motion_only.T_cur_prev, 50, 1e-12);
    ASSERT_TRUE(motion_only.ok() && joint.ok()) << "trial " << k;
    ratio_motion += motion_only.T_cur_prev.translation().x() / tx / kTrials;
    ratio_joint += joint.T_cur_prev.translation().x() / tx / kTrials;
  }
  EXPECT_LT(ratio_motion, 0.95);
  EXPECT_NEAR(ratio_joint, 1.0, 0.03);
}

TEST(JointRefinement, FailsOnTooFewPointsWithTheStartPose) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(2, 0.0));
  const std::vector<StereoPoint> pts = points_of(p);
  const SE3 start(SO3::exp(Vec3(0.0, 0.01, 0.0)), Vec3(0.01, 0.0, 0.0));
  const SolverResult res = refine_joint(pts, p.camera, start, 10, 1e-10);
  EXPECT_FALSE(res.ok());
  EXPECT_THAT(res.T_cur_prev, SE3Near(start, 0.0, 0.0));
}

}  // namespace
}  // namespace esvo::estimation
