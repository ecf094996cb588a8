// Estimation: the vectorised RANSAC inlier count (and inlier collection) agrees with its plain C++ twin
// bit for bit at every level, including points exactly at the threshold, unprojectable and non-finite
// points, and the early-exit contract; the twin agrees with stereo_residual + is_inlier.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/inlier_count.hpp"
#include "esvo/estimation/small_solve.hpp"
#include "support/lanes_isa.hpp"

namespace esvo::estimation {
namespace {

class InlierCount : public test::IsaTest {};

const RectifiedStereoCamera kCamera{226.38, 173.6, 133.2, 0.0999};

SE3 random_pose(Rng& rng, double scale) {
  Vec6 xi;
  for (int k = 0; k < 6; ++k) xi(k) = scale * rng.uniform(-1.0, 1.0);
  return SE3::exp(xi);
}

// Points in front of the rig, current observations near their true projections under T (some far off).
std::vector<StereoPoint> random_points(Rng& rng, std::size_t n, const SE3& T) {
  std::vector<StereoPoint> pts(n);
  for (std::size_t i = 0; i < n; ++i) {
    StereoPoint& p = pts[i];
    p.X_prev = Vec3(rng.uniform(-2.0, 2.0), rng.uniform(-1.5, 1.5), rng.uniform(0.5, 6.0));
    const Vec3 q = T * p.X_prev;
    const double noise = rng.uniform01() < 0.3 ? 20.0 : 1.5;
    p.obs_cur = Vec4(kCamera.f * q.x() / q.z() + kCamera.cx + noise * rng.uniform(-1.0, 1.0),
                     kCamera.f * q.y() / q.z() + kCamera.cy + noise * rng.uniform(-1.0, 1.0),
                     kCamera.f * (q.x() - kCamera.baseline_m) / q.z() + kCamera.cx + noise * rng.uniform(-1.0, 1.0),
                     kCamera.f * q.y() / q.z() + kCamera.cy + noise * rng.uniform(-1.0, 1.0));
    p.quad_index = static_cast<std::uint32_t>(i);
  }
  return pts;
}

// The twin's decision for every point (collect_inliers_scalar), checked against its definition:
// stereo_residual + is_inlier, away from the threshold (the two orders of R X + t may differ there).
std::vector<std::uint32_t> twin_inliers(const StereoPointsSoA& soa, const std::vector<StereoPoint>& pts, const Mat3& R,
                                        const Vec3& t, double thr_sq) {
  std::vector<std::uint32_t> indices{5};
  collect_inliers_scalar(soa, kCamera, R, t, thr_sq, &indices);
  std::vector<std::uint32_t> near, far;
  Vec4 r;
  for (std::uint32_t i = 0; i < pts.size(); ++i) {
    if (stereo_residual(kCamera, R, t, pts[i], &r) && is_inlier(r, thr_sq * (1.0 - 1e-9))) near.push_back(i);
    if (stereo_residual(kCamera, R, t, pts[i], &r) && is_inlier(r, thr_sq * (1.0 + 1e-9))) far.push_back(i);
  }
  EXPECT_TRUE(std::includes(indices.begin(), indices.end(), near.begin(), near.end()));
  EXPECT_TRUE(std::includes(far.begin(), far.end(), indices.begin(), indices.end()));
  return indices;
}

// The kernels at the test's level against the twins: the same indices, and for every must_beat the
// same count (exact when above must_beat, else <= it).
void expect_agree_one(const std::vector<StereoPoint>& pts, const Mat3& R, const Vec3& t, double thr_sq) {
  StereoPointsSoA soa;
  soa.assign(pts);
  const std::vector<std::uint32_t> expected_indices = twin_inliers(soa, pts, R, t, thr_sq);
  const auto exact = static_cast<std::uint32_t>(expected_indices.size());
  const auto n = static_cast<std::uint32_t>(pts.size());
  std::vector<std::uint32_t> indices{99};  // collect_inliers clears it first
  collect_inliers(soa, kCamera, R, t, thr_sq, &indices);
  EXPECT_EQ(indices, expected_indices);
  for (std::uint32_t must_beat = 0; must_beat <= n + 1; ++must_beat) {
    const std::uint32_t got = count_inliers(soa, kCamera, R, t, thr_sq, must_beat);
    EXPECT_EQ(got, count_inliers_scalar(soa, kCamera, R, t, thr_sq, must_beat)) << "must_beat " << must_beat;
    if (exact > must_beat || must_beat == 0) {
      EXPECT_EQ(got, exact) << "n " << n << " must_beat " << must_beat;
    } else {
      EXPECT_LE(got, must_beat) << "n " << n << " must_beat " << must_beat;
    }
  }
}

void expect_agree(const std::vector<StereoPoint>& pts, const Mat3& R, const Vec3& t, double thr_sq) {
  expect_agree_one(pts, R, t, thr_sq);
}

TEST_P(InlierCount, AgreesWithScalarOnRandomProblems) {
  Rng rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const SE3 T = random_pose(rng, 0.1);
    const std::size_t n = static_cast<std::size_t>(trial % 37);  // empty, below, at and above lane multiples
    const std::vector<StereoPoint> pts = random_points(rng, n, T);
    const SE3 hyp = random_pose(rng, 0.01) * T;
    expect_agree(pts, hyp.rotation_matrix(), hyp.translation(), 4.0);
  }
}

// The larger of a point's two squared errors, computed as count_inliers_scalar does.
double twin_worst_error(const StereoPoint& s, const Mat3& R, const Vec3& t) {
  const Vec3& X = s.X_prev;
  const double px = ((R(0, 0) * X(0) + R(0, 1) * X(1)) + R(0, 2) * X(2)) + t(0);
  const double py = ((R(1, 0) * X(0) + R(1, 1) * X(1)) + R(1, 2) * X(2)) + t(1);
  const double pz = (R(2, 0) * X(0) + (R(2, 1) * X(1) + R(2, 2) * X(2))) + t(2);
  const double inv_z = 1.0 / pz;
  const double e0 = s.obs_cur(0) - (kCamera.f * (px * inv_z) + kCamera.cx);
  const double e1 = s.obs_cur(1) - (kCamera.f * (py * inv_z) + kCamera.cy);
  const double e2 = s.obs_cur(2) - (kCamera.f * ((px - kCamera.baseline_m) * inv_z) + kCamera.cx);
  const double e3 = s.obs_cur(3) - (kCamera.f * (py * inv_z) + kCamera.cy);
  return std::max(e0 * e0 + e1 * e1, e2 * e2 + e3 * e3);
}

// Thresholds set to a point's own squared error (not an inlier: strict <) and the next double up
// (an inlier): any lane operation done differently from the twin flips one of these.
TEST_P(InlierCount, DecidesPointsExactlyAtTheThreshold) {
  Rng rng(11);
  int flips = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const SE3 T = random_pose(rng, 0.1);
    const std::vector<StereoPoint> pts = random_points(rng, 29, T);
    const Mat3 R = T.rotation_matrix();
    const Vec3& t = T.translation();
    StereoPointsSoA soa;
    soa.assign(pts);
    for (const StereoPoint& p : pts) {
      const double worst = twin_worst_error(p, R, t);
      const std::uint32_t at = count_inliers_scalar(soa, kCamera, R, t, worst, 0);
      const std::uint32_t above = count_inliers_scalar(soa, kCamera, R, t, std::nextafter(worst, 1e300), 0);
      flips += above > at ? 1 : 0;
      expect_agree(pts, R, t, worst);
      expect_agree(pts, R, t, std::nextafter(worst, 1e300));
    }
  }
  EXPECT_GT(flips, 2000);  // the boundary cases were really exercised
}

TEST_P(InlierCount, UnprojectableAndNonFinitePointsAreNeverInliers) {
  Rng rng(3);
  const SE3 T = random_pose(rng, 0.05);
  std::vector<StereoPoint> pts = random_points(rng, 19, T);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  pts[0].X_prev.z() = -1.0;             // behind the camera
  pts[3].X_prev = Vec3(0.0, 0.0, 0.0);  // z = t_z, possibly below kMinProjectionDepthM
  pts[5].X_prev.x() = nan;
  pts[8].X_prev.z() = inf;
  pts[9].obs_cur(2) = nan;
  pts[12].obs_cur(1) = -inf;
  pts[17].X_prev.y() = inf;
  const Mat3 R = T.rotation_matrix();
  expect_agree(pts, R, T.translation(), 100.0);
  expect_agree(pts, R, T.translation(), 1e300);
  // A pose that puts every point (and the padding, if it were a real point) in front of the camera.
  expect_agree(pts, R, Vec3(0.0, 0.0, 100.0), 1e300);
  // A pose that puts every point behind the camera: no inliers at all.
  expect_agree(pts, R, Vec3(0.0, 0.0, -100.0), 1e300);
}

TEST_P(InlierCount, AssignReusesTheBufferAndPads) {
  Rng rng(5);
  const SE3 T = random_pose(rng, 0.05);
  StereoPointsSoA soa;
  soa.assign(random_points(rng, 17, T));
  EXPECT_EQ(soa.size(), 17U);
  EXPECT_EQ(soa.stride(), 24U);
  for (std::size_t i = 17; i < 24; ++i) EXPECT_TRUE(std::isnan(soa.array(2)[i]));  // padding never projects
  soa.assign(random_points(rng, 3, T));
  EXPECT_EQ(soa.size(), 3U);
  EXPECT_EQ(soa.stride(), 8U);
}

ESVO_INSTANTIATE_ISA_TESTS(InlierCount);

}  // namespace
}  // namespace esvo::estimation
