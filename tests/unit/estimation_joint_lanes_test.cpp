// Estimation: the joint refinement's reduced system computed in vector lanes (joint_lanes.hpp), and the
// back-substituted point steps, are bit-identical to their plain C++ twins at every level; the twins
// equal the Eigen formulation written out here to rounding.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstring>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/joint_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"
#include "support/lanes_isa.hpp"
#include "support/stereo_pose_problem.hpp"

namespace esvo::estimation {
namespace {

class JointLanes : public test::IsaTest {};

// --- The reference: the Eigen code of pose_solver.cpp's joint_step before joint_lanes.
struct RefProjection {
  Vec4 pred;
  Eigen::Matrix<double, 4, 3> J;
};

bool ref_project(const RectifiedStereoCamera& camera, const Vec3& p, RefProjection* out) {
  const double z = p.z();
  if (!(z >= kMinProjectionDepthM)) return false;
  const double inv_z = 1.0 / z;
  const double f = camera.f;
  const double xl = p.x() * inv_z;
  const double xr = (p.x() - camera.baseline_m) * inv_z;
  const double yn = p.y() * inv_z;
  out->pred(0) = f * xl + camera.cx;
  out->pred(1) = f * yn + camera.cy;
  out->pred(2) = f * xr + camera.cx;
  out->pred(3) = out->pred(1);
  const double fz = f * inv_z;
  out->J.setZero();
  out->J(0, 0) = fz;
  out->J(0, 2) = -fz * xl;
  out->J(1, 1) = fz;
  out->J(1, 2) = -fz * yn;
  out->J(2, 0) = fz;
  out->J(2, 2) = -fz * xr;
  out->J(3, 1) = fz;
  out->J(3, 2) = -fz * yn;
  return true;
}

struct RefBlocks {
  std::vector<Mat3> HXX_inv;
  std::vector<Eigen::Matrix<double, 6, 3>> HpX;
  std::vector<Vec3> bX;
};

bool ref_reduced(std::span<const StereoPoint> points, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                 const Mat3& R, const Vec3& t, RefBlocks* ws, Mat6* S_out, Vec6* g_out) {
  Mat6 S = Mat6::Zero();
  Vec6 g = Vec6::Zero();
  const std::size_t n = points.size();
  ws->HXX_inv.resize(n);
  ws->HpX.resize(n);
  ws->bX.resize(n);
  RefProjection prev, cur;
  for (std::size_t i = 0; i < n; ++i) {
    if (!ref_project(camera, X[i], &prev)) return false;
    const Vec3 p = R * X[i] + t;
    if (!ref_project(camera, p, &cur)) return false;
    const Vec4 r_prev = points[i].obs_prev - prev.pred;
    const Vec4 r_cur = points[i].obs_cur - cur.pred;
    Eigen::Matrix<double, 4, 6> J_motion;
    J_motion.leftCols<3>() = cur.J;
    J_motion.rightCols<3>() = -cur.J * hat(p);
    const Eigen::Matrix<double, 4, 3> J_point = cur.J * R;
    S.noalias() += J_motion.transpose() * J_motion;
    g.noalias() += J_motion.transpose() * r_cur;
    const Mat3 HXX = prev.J.transpose() * prev.J + J_point.transpose() * J_point;
    ws->HpX[i].noalias() = J_motion.transpose() * J_point;
    ws->bX[i].noalias() = prev.J.transpose() * r_prev + J_point.transpose() * r_cur;
    const Eigen::LDLT<Mat3> ldlt(HXX);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return false;
    ws->HXX_inv[i] = ldlt.solve(Mat3::Identity());
    S.noalias() -= ws->HpX[i] * ws->HXX_inv[i] * ws->HpX[i].transpose();
    g.noalias() -= ws->HpX[i] * (ws->HXX_inv[i] * ws->bX[i]);
  }
  *S_out = S;
  *g_out = g;
  return true;
}

template <class A>
bool same_bits(const A& a, const A& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * static_cast<std::size_t>(a.size())) == 0;
}

bool close(const double* a, const double* b, int n) {
  for (int k = 0; k < n; ++k) {
    if (!(std::abs(a[k] - b[k]) <= 1e-9 * (1.0 + std::abs(b[k])))) return false;
  }
  return true;
}

// The kernels at the test's level against the twins, bit for bit; the twins against the Eigen
// formulation above (the maths they stand for), to rounding.
void expect_same_one(std::span<const StereoPoint> pts, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                     const SE3& T, Rng& rng) {
  const Mat3 R = T.rotation_matrix();
  const Vec3& t = T.translation();
  RefBlocks ref_ws;
  Mat6 S_ref, S_twin, S;
  Vec6 g_ref, g_twin, g;
  const bool ref_ok = ref_reduced(pts, X, camera, R, t, &ref_ws, &S_ref, &g_ref);
  JointBlocks blocks, blocks_twin;
  const bool twin_ok = joint_reduced_system_scalar(pts, X, camera, R, t, &blocks_twin, &S_twin, &g_twin);
  const bool ok = joint_reduced_system(pts, X, camera, R, t, &blocks, &S, &g);
  ASSERT_EQ(ok, twin_ok);
  ASSERT_EQ(twin_ok, ref_ok);
  if (!ok) return;
  for (int r = 0; r < 6; ++r) {
    for (int c = r; c < 6; ++c) {
      ASSERT_EQ(std::memcmp(&S(r, c), &S_twin(r, c), sizeof(double)), 0) << "S(" << r << "," << c << ")";
      ASSERT_EQ(S(c, r) == 0.0 || r == c, true);  // the strictly lower part is left zero
      ASSERT_TRUE(close(&S_twin(r, c), &S_ref(r, c), 1)) << "S(" << r << "," << c << ")";
    }
  }
  ASSERT_TRUE(same_bits(g, g_twin));
  ASSERT_TRUE(close(g_twin.data(), g_ref.data(), 6));
  Vec6 delta;
  for (int k = 0; k < 6; ++k) delta(k) = 1e-3 * rng.uniform(-1.0, 1.0);
  std::vector<Vec3> dX, dX_twin;
  joint_back_substitute(blocks, delta, &dX);
  joint_back_substitute_scalar(blocks_twin, delta, &dX_twin);
  ASSERT_EQ(dX.size(), pts.size());
  ASSERT_EQ(dX_twin.size(), pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Vec3 expected = ref_ws.HXX_inv[i] * (ref_ws.bX[i] - ref_ws.HpX[i].transpose() * delta);
    ASSERT_TRUE(same_bits(dX[i], dX_twin[i])) << "point " << i;
    ASSERT_TRUE(close(dX_twin[i].data(), expected.data(), 3)) << "point " << i;
  }
}

void expect_same(std::span<const StereoPoint> pts, const std::vector<Vec3>& X, const RectifiedStereoCamera& camera,
                 const SE3& T, Rng& rng) {
  expect_same_one(pts, X, camera, T, rng);
}

TEST_P(JointLanes, MatchesTheTwinsBitForBit) {
  int solved = 0;
  for (int problem = 0; problem < 20; ++problem) {
    test::PoseProblemOptions o = problem % 2 == 0 ? test::mvsec_like(0, 0.2) : test::dsec_like(0, 0.2);
    o.num_quads = 3 + problem * 7;  // 3 .. 136 points: every lane remainder
    o.seed = static_cast<std::uint64_t>(problem + 11);
    const test::PoseProblem p = test::make_pose_problem(o);
    std::vector<StereoPoint> pts;
    triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
    Rng rng(static_cast<std::uint64_t>(problem));
    std::vector<Vec3> X(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) X[i] = pts[i].X_prev;
    expect_same(pts, X, p.camera, p.T_cur_prev, rng);
    // Perturbed points and motion, as in later iterations.
    for (Vec3& x : X)
      x += Vec3(0.01 * rng.uniform(-1.0, 1.0), 0.01 * rng.uniform(-1.0, 1.0), 0.05 * rng.uniform(-1.0, 1.0));
    expect_same(pts, X, p.camera, SE3::exp((Vec6() << 0.01, 0.0, 0.02, 0.003, -0.002, 0.001).finished()) * p.T_cur_prev,
                rng);
    expect_same(pts, X, p.camera, SE3(), rng);
    solved += 3;
  }
  EXPECT_EQ(solved, 60);
}

TEST_P(JointLanes, FailsWhereTheReferenceFails) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(21, 0.0));
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
  Rng rng(1);
  for (const std::size_t bad : {std::size_t{0}, std::size_t{9}, pts.size() - 1}) {
    std::vector<Vec3> X(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) X[i] = pts[i].X_prev;
    X[bad].z() = -1.0;  // behind the previous camera
    expect_same(pts, X, p.camera, p.T_cur_prev, rng);
    JointBlocks blocks;
    Mat6 S;
    Vec6 g;
    EXPECT_FALSE(joint_reduced_system(pts, X, p.camera, p.T_cur_prev.rotation_matrix(), p.T_cur_prev.translation(),
                                      &blocks, &S, &g));
  }
  // Behind the current camera.
  std::vector<Vec3> X(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) X[i] = pts[i].X_prev;
  expect_same(pts, X, p.camera, SE3(SO3(), Vec3(0.0, 0.0, -3.0)), rng);
}

// The lanes' 3×3 inverse against the scalar one (itself tested against Eigen), over SPD matrices
// with every diagonal order (pivot sequence), ties, and matrices with non-positive pivots.
TEST_P(JointLanes, LdltInverseInLanesMatchesTheScalarOne) {
  Rng rng(77);
  int failures = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Mat3 A[8];
    const std::size_t count = 1 + trial % 8;
    for (std::size_t k = 0; k < count; ++k) {
      Mat3 M = Mat3::Zero();
      const Vec3 scale(std::pow(10.0, rng.uniform(-2.0, 2.0)), std::pow(10.0, rng.uniform(-2.0, 2.0)),
                       std::pow(10.0, rng.uniform(-2.0, 2.0)));
      for (int j = 0; j < 3 + trial % 3; ++j) {
        const Vec3 v(scale.x() * rng.uniform(-1.0, 1.0), scale.y() * rng.uniform(-1.0, 1.0),
                     scale.z() * rng.uniform(-1.0, 1.0));
        M += v * v.transpose();
      }
      if (rng.uniform01() < 0.1) M(1, 1) = M(0, 0);                      // a tie on the diagonal
      if (rng.uniform01() < 0.1) M -= 2.0 * M(2, 2) * Mat3::Identity();  // indefinite
      A[k] = M;
    }
    Mat3 inv[8];
    bool ok[8];
    ldlt_inverse3_lanes(std::span<const Mat3>(A, count), inv, ok);
    for (std::size_t k = 0; k < count; ++k) {
      Mat3 expected;
      const bool expected_ok = ldlt_inverse3(A[k], &expected);
      ASSERT_EQ(ok[k], expected_ok) << "A =\n" << A[k];
      if (ok[k]) {
        ASSERT_TRUE(same_bits(inv[k], expected)) << "A =\n" << A[k];
      }
      failures += ok[k] ? 0 : 1;
    }
  }
  EXPECT_GT(failures, 1000);
}

ESVO_INSTANTIATE_ISA_TESTS(JointLanes);

}  // namespace
}  // namespace esvo::estimation
