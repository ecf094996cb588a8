// Estimation: the solvers' per-point sums in vector lanes (pose_lanes.hpp) are bit-identical to their
// plain C++ twins at every level (cost, H, b of the motion-only normal equations, the reprojection cost
// and the joint cost), and the twins equal the scalar loops written out here to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/pose_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"
#include "support/lanes_isa.hpp"
#include "support/stereo_pose_problem.hpp"

namespace esvo::estimation {
namespace {

class PoseLanes : public test::IsaTest {};

constexpr double kInf = std::numeric_limits<double>::infinity();

// --- The reference: the normal equations and costs as Eigen expressions.
// Cost at (R, t) and the normal equations there (upper triangle of H only); +inf if a point cannot
// be projected. Same maths as stereo_residual's Jacobian, specialised: the two v rows of a point are
// identical, so they enter H once with weight 2, and H gets rank-1 updates of its upper triangle.
double ref_accumulate(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                      const Vec3& t, Mat6* H, Vec6* b) noexcept {
  H->setZero();
  b->setZero();
  double cost = 0.0;
  const double f = camera.f;
  for (const StereoPoint& point : points) {
    const Vec3 p = R * point.X_prev + t;
    const double z = p.z();
    if (!(z >= kMinProjectionDepthM)) return kInf;
    const double inv_z = 1.0 / z;
    const double xl = p.x() * inv_z;
    const double xr = (p.x() - camera.baseline_m) * inv_z;
    const double yn = p.y() * inv_z;
    const double r_lu = point.obs_cur(0) - (f * xl + camera.cx);
    const double r_v = point.obs_cur(1) - (f * yn + camera.cy);
    const double r_ru = point.obs_cur(2) - (f * xr + camera.cx);
    const double r_rv = point.obs_cur(3) - (f * yn + camera.cy);
    cost += r_lu * r_lu + r_v * r_v + r_ru * r_ru + r_rv * r_rv;
    // Rows of d(prediction)/dδ = -dr/dδ: [a, p × a] for a = dπ/dp of each image coordinate.
    const double fz = f * inv_z;
    const Vec3 a_lu(fz, 0.0, -fz * xl);
    const Vec3 a_v(0.0, fz, -fz * yn);
    const Vec3 a_ru(fz, 0.0, -fz * xr);
    Vec6 j_lu, j_v, j_ru;
    j_lu << a_lu, p.cross(a_lu);
    j_v << a_v, p.cross(a_v);
    j_ru << a_ru, p.cross(a_ru);
    for (int c = 0; c < 6; ++c) {
      for (int r = 0; r <= c; ++r) {
        (*H)(r, c) += j_lu(r) * j_lu(c) + 2.0 * j_v(r) * j_v(c) + j_ru(r) * j_ru(c);
      }
    }
    // b = -Σ Jᵀ r = Σ rowsᵀ r; the Gauss-Newton step solves H δ = b.
    b->noalias() += j_lu * r_lu + j_v * (r_v + r_rv) + j_ru * r_ru;
  }
  return std::isfinite(cost) ? cost : kInf;
}

double ref_cost_at(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                   const Vec3& t) noexcept {
  double cost = 0.0;
  Vec4 r;
  for (const StereoPoint& point : points) {
    if (!stereo_residual(camera, R, t, point, &r)) return kInf;
    cost += r.squaredNorm();
  }
  return std::isfinite(cost) ? cost : kInf;
}

// The scalar joint cost as pose_solver.cpp had it (its project_stereo inlined).
bool ref_project(const RectifiedStereoCamera& camera, const Vec3& p, Vec4* pred) noexcept {
  const double z = p.z();
  if (!(z >= kMinProjectionDepthM)) return false;
  const double inv_z = 1.0 / z;
  const double f = camera.f;
  const double xl = p.x() * inv_z;
  const double xr = (p.x() - camera.baseline_m) * inv_z;
  const double yn = p.y() * inv_z;
  (*pred)(0) = f * xl + camera.cx;
  (*pred)(1) = f * yn + camera.cy;
  (*pred)(2) = f * xr + camera.cx;
  (*pred)(3) = (*pred)(1);
  return true;
}

double ref_joint_cost(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                      const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept {
  double cost = 0.0;
  Vec4 pred;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!ref_project(camera, X[i], &pred)) return kInf;
    cost += (points[i].obs_prev - pred).squaredNorm();
    if (!ref_project(camera, R * X[i] + t, &pred)) return kInf;
    cost += (points[i].obs_cur - pred).squaredNorm();
  }
  return std::isfinite(cost) ? cost : kInf;
}

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Within rounding of each other (both infinite, or relatively 1e-9 apart).
void expect_close(double a, double b, const char* what) {
  if (std::isinf(a) || std::isinf(b)) {
    EXPECT_EQ(a, b) << what;
  } else {
    EXPECT_NEAR(a, b, 1e-9 * (1.0 + std::abs(b))) << what;
  }
}

// The kernels at the test's level against the twins, bit for bit; the twins against the reference
// loops above (the maths they stand for), to rounding.
void expect_same_one(std::span<const StereoPoint> pts, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                     const SE3& T) {
  const Mat3 R = T.rotation_matrix();
  const Vec3& t = T.translation();
  Mat6 H_twin, H, H_ref;
  Vec6 b_twin, b, b_ref;
  const double c_twin = accumulate_scalar(pts, camera, R, t, &H_twin, &b_twin);
  const double c = accumulate_lanes(pts, camera, R, t, &H, &b);
  ASSERT_TRUE(same(c, c_twin)) << c << " vs " << c_twin << " n " << pts.size();
  if (std::isfinite(c)) {
    ASSERT_EQ(std::memcmp(H.data(), H_twin.data(), sizeof(double) * 36), 0);
    ASSERT_EQ(std::memcmp(b.data(), b_twin.data(), sizeof(double) * 6), 0);
  }
  const double rc = cost_scalar(pts, camera, R, t);
  ASSERT_TRUE(same(cost_lanes(pts, camera, R, t), rc));
  const double jc = joint_cost_scalar(pts, X, camera, R, t);
  ASSERT_TRUE(same(joint_cost_lanes(pts, X, camera, R, t), jc));
  expect_close(c_twin, ref_accumulate(pts, camera, R, t, &H_ref, &b_ref), "accumulate");
  if (std::isfinite(c_twin)) {
    for (int k = 0; k < 36; ++k) expect_close(H_twin.data()[k], H_ref.data()[k], "H");
    for (int k = 0; k < 6; ++k) expect_close(b_twin(k), b_ref(k), "b");
  }
  expect_close(rc, ref_cost_at(pts, camera, R, t), "cost");
  expect_close(jc, ref_joint_cost(pts, X, camera, R, t), "joint cost");
}

void expect_same(std::span<const StereoPoint> pts, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                 const SE3& T) {
  expect_same_one(pts, X, camera, T);
}

TEST_P(PoseLanes, MatchTheScalarLoopsBitForBit) {
  int finite = 0;
  for (int problem = 0; problem < 30; ++problem) {
    test::PoseProblemOptions o = problem % 2 == 0 ? test::mvsec_like(0, 0.3) : test::dsec_like(0, 0.3);
    o.num_quads = 1 + problem * 3;  // 1 .. 88 points: every lane remainder
    o.seed = static_cast<std::uint64_t>(problem + 3);
    const test::PoseProblem p = test::make_pose_problem(o);
    std::vector<StereoPoint> pts;
    triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
    std::vector<Vec3> X(pts.size());
    Rng rng(static_cast<std::uint64_t>(problem));
    for (std::size_t i = 0; i < pts.size(); ++i) {
      X[i] = pts[i].X_prev +
             Vec3(0.01 * rng.uniform(-1.0, 1.0), 0.01 * rng.uniform(-1.0, 1.0), 0.02 * rng.uniform(-1.0, 1.0));
    }
    for (const SE3& T : {p.T_cur_prev, SE3(), SE3::exp((Vec6() << 0.2, -0.1, 0.3, 0.1, 0.05, -0.2).finished())}) {
      expect_same(pts, X, p.camera, T);
      finite += std::isfinite(ref_cost_at(pts, p.camera, T.rotation_matrix(), T.translation())) ? 1 : 0;
    }
  }
  EXPECT_GT(finite, 60);
}

TEST_P(PoseLanes, InfiniteWhereAPointCannotBeProjected) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(19, 0.0));
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
  for (const std::size_t bad : {std::size_t{0}, std::size_t{8}, pts.size() - 1}) {
    std::vector<StereoPoint> q = pts;
    std::vector<Vec3> X(q.size());
    q[bad].X_prev.z() = -2.0;  // behind both cameras
    for (std::size_t i = 0; i < q.size(); ++i) X[i] = q[i].X_prev;
    expect_same(q, X, p.camera, p.T_cur_prev);
    Mat6 H;
    Vec6 b;
    EXPECT_EQ(accumulate_lanes(q, p.camera, p.T_cur_prev.rotation_matrix(), p.T_cur_prev.translation(), &H, &b), kInf);
    // Non-finite observations: a NaN cost becomes +inf too.
    q = pts;
    q[bad].obs_cur(1) = std::numeric_limits<double>::quiet_NaN();
    expect_same(q, X, p.camera, p.T_cur_prev);
  }
}

ESVO_INSTANTIATE_ISA_TESTS(PoseLanes);

}  // namespace
}  // namespace esvo::estimation
