// Estimation: the vectorised RANSAC inlier count (and inlier collection) agrees with the scalar stereo_residual + is_inlier
// decisions bit for bit (dispatched kernel and baseline build), including points exactly at the
// threshold, unprojectable and non-finite points, and the early-exit contract.
#include <gtest/gtest.h>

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

std::uint32_t exact_count(const std::vector<StereoPoint>& pts, const Mat3& R, const Vec3& t, double thr_sq) {
  std::uint32_t count = 0;
  Vec4 r;
  for (const StereoPoint& p : pts) count += (stereo_residual(kCamera, R, t, p, &r) && is_inlier(r, thr_sq)) ? 1 : 0;
  return count;
}

// Every kernel against the exact count, for every must_beat: exact when above must_beat, else <= it.
void expect_agree_one(const std::vector<StereoPoint>& pts, const Mat3& R, const Vec3& t, double thr_sq) {
  StereoPointsSoA soa;
  soa.assign(pts);
  const std::uint32_t exact = exact_count(pts, R, t, thr_sq);
  const auto n = static_cast<std::uint32_t>(pts.size());
  std::vector<std::uint32_t> expected_indices;
  Vec4 r;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (stereo_residual(kCamera, R, t, pts[i], &r) && is_inlier(r, thr_sq)) expected_indices.push_back(i);
  }
  std::vector<std::uint32_t> indices{99};  // collect_inliers clears it first
  collect_inliers(soa, kCamera, R, t, thr_sq, &indices);
  EXPECT_EQ(indices, expected_indices);
  indices = {7, 7};
  collect_inliers_baseline(soa, kCamera, R, t, thr_sq, &indices);
  EXPECT_EQ(indices, expected_indices);
  for (std::uint32_t must_beat = 0; must_beat <= n + 1; ++must_beat) {
    const std::uint32_t got[3] = {count_inliers(soa, kCamera, R, t, thr_sq, must_beat),
                                  count_inliers_baseline(soa, kCamera, R, t, thr_sq, must_beat),
                                  count_inliers_scalar(pts, kCamera, R, t, thr_sq, must_beat)};
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t g = got[k];
      if (exact > must_beat || must_beat == 0) {
        EXPECT_EQ(g, exact) << "kernel " << k << " n " << n << " must_beat " << must_beat;
      } else {
        EXPECT_LE(g, must_beat) << "n " << n << " must_beat " << must_beat;
      }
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

// Thresholds set to a point's own squared error (not an inlier: strict <) and the next double up
// (an inlier): any lane operation done differently from the scalar code flips one of these.
TEST_P(InlierCount, DecidesPointsExactlyAtTheThreshold) {
  Rng rng(11);
  int flips = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const SE3 T = random_pose(rng, 0.1);
    const std::vector<StereoPoint> pts = random_points(rng, 29, T);
    const Mat3 R = T.rotation_matrix();
    const Vec3& t = T.translation();
    for (const StereoPoint& p : pts) {
      Vec4 r;
      ASSERT_TRUE(stereo_residual(kCamera, R, t, p, &r));
      const double el = r(0) * r(0) + r(1) * r(1);
      const double er = r(2) * r(2) + r(3) * r(3);
      const double worst = std::max(el, er);
      const std::uint32_t at = exact_count(pts, R, t, worst);
      const std::uint32_t above = exact_count(pts, R, t, std::nextafter(worst, 1e300));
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
  pts[0].X_prev.z() = -1.0;               // behind the camera
  pts[3].X_prev = Vec3(0.0, 0.0, 0.0);    // z = t_z, possibly below kMinProjectionDepthM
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
