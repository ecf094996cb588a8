// Estimation: 3-point RANSAC + Gauss-Newton on synthetic stereo pose problems with known motion.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>
#include <string>

#include "esvo/common/thread_pool.hpp"
#include "esvo/estimation/motion_estimator.hpp"
#include "esvo/estimation/pose_solver.hpp"
#include "support/se3_matchers.hpp"
#include "support/stereo_pose_problem.hpp"

namespace esvo::estimation {
namespace {

using test::SE3Near;

constexpr double kDeg = std::numbers::pi / 180.0;

// Accuracy bounds: translation within 1 % of the motion, rotation within 0.05° (MVSEC-like: 0.1°),
// but never below the noise floor of the estimator on these rigs. σ = 0.3 px on all four observations
// puts noise into the triangulated points, which the method (like libviso2) treats as exact: the
// estimate on the TRUE inliers from the TRUE pose (no RANSAC involved) is off by 0.8-1.2 mm on average
// and up to 2.2 mm / 0.075° on the MVSEC-like rig (f b ≈ 23 px·m, depths 1-5 m), and by 1.3-2.2 mm,
// up to 4.8 mm / 0.045° on the DSEC-like one (f b ≈ 340 px·m, depths 4-40 m) (worst of 50 problem
// seeds, 60 inliers). Hence floors of 3 mm and 5 mm instead of the 1 mm. That RANSAC itself
// loses nothing is checked much tighter: against that oracle, and exactly on noise-free data.
struct Bounds {
  double translation_m;
  double rotation_rad;
};
Bounds bounds_for(bool dsec, const SE3& motion) {
  const double one_percent = 0.01 * motion.translation().norm();
  return dsec ? Bounds{std::max(5e-3, one_percent), 0.05 * kDeg} : Bounds{std::max(3e-3, one_percent), 0.1 * kDeg};
}
double max_translation_err_m(const SE3& motion) { return bounds_for(false, motion).translation_m; }
constexpr double kMaxRotationErrRad = 0.1 * kDeg;

// The answer RANSAC should find: Gauss-Newton from the true pose on the true inliers, then the same
// two refinement passes as estimate_motion (inliers recomputed, refined again) with the motion-only
// refinement (kMotionOnly).
SE3 oracle_estimate(const test::PoseProblem& p, const EstimationConfig& config) {
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, config.triangulation, &pts);
  std::vector<StereoPoint> subset;
  for (const StereoPoint& s : pts) {
    if (!p.is_outlier[s.quad_index]) subset.push_back(s);
  }
  SE3 T = solve_pose(subset, p.camera, p.T_cur_prev, 50, 1e-12).T_cur_prev;
  const double thr_sq = config.ransac.inlier_threshold_px * config.ransac.inlier_threshold_px;
  for (int pass = 0; pass < 2; ++pass) {
    subset.clear();
    for (const StereoPoint& s : pts) {
      Vec4 r;
      if (stereo_residual(p.camera, T, s, &r) && is_inlier(r, thr_sq)) subset.push_back(s);
    }
    T = solve_pose(subset, p.camera, T, config.pose_solver.max_iterations, config.pose_solver.convergence_step)
            .T_cur_prev;
  }
  return T;
}

// The default config with the motion-only final refinement that oracle_estimate reproduces.
const EstimationConfig kMotionOnly = [] {
  EstimationConfig c;
  c.pose_solver.refinement = Refinement::Motion;
  return c;
}();

struct Case {
  const char* rig;
  double outlier_ratio;
};

class RansacRecovers : public ::testing::TestWithParam<Case> {};

TEST_P(RansacRecovers, MotionAndInliers) {
  const Case c = GetParam();
  const bool dsec = std::string(c.rig) == "dsec";
  const test::PoseProblem p =
      test::make_pose_problem(dsec ? test::dsec_like(150, c.outlier_ratio) : test::mvsec_like(150, c.outlier_ratio));
  const EstimationConfig& config = kMotionOnly;
  Rng rng = Rng::derive(0, "ransac", 0);
  const MotionEstimate est = estimate_motion(p.quads, p.camera, config, rng, SE3());
  ASSERT_EQ(est.status, EstimateStatus::Ok) << status_name(est.status);
  const Bounds b = bounds_for(dsec, p.T_cur_prev);
  EXPECT_THAT(est.T_cur_prev, SE3Near(p.T_cur_prev, b.translation_m, b.rotation_rad));
  // RANSAC finds the consensus of the true inliers (to the refinement's convergence tolerance).
  EXPECT_THAT(est.T_cur_prev, SE3Near(oracle_estimate(p, config), 1e-6, 1e-7));

  // Report counts.
  EXPECT_EQ(est.usable_quads, p.quads.size());
  EXPECT_EQ(est.ransac.hypotheses, static_cast<std::uint32_t>(config.ransac.iterations));
  EXPECT_LE(est.ransac.valid_hypotheses, est.ransac.hypotheses);
  EXPECT_GT(est.ransac.valid_hypotheses, est.ransac.hypotheses / 2);
  ASSERT_EQ(est.ransac.chosen_samples.size(), 1U);
  const auto& s = est.ransac.chosen_samples[0];
  EXPECT_TRUE(s[0] != s[1] && s[0] != s[2] && s[1] != s[2]);
  for (const auto i : s) {
    ASSERT_LT(i, p.quads.size());
    EXPECT_FALSE(p.is_outlier[i]) << "the best sample contains outlier quad " << i;
  }

  // The inliers are the true inliers: no outlier, and (σ = 0.3 px against a 2 px threshold) almost all
  // of the true ones.
  const auto true_inliers = static_cast<std::uint32_t>(p.quads.size()) - p.num_outliers;
  EXPECT_TRUE(std::is_sorted(est.inlier_indices.begin(), est.inlier_indices.end()));
  std::uint32_t false_inliers = 0;
  for (const auto i : est.inlier_indices) false_inliers += p.is_outlier[i] ? 1U : 0U;
  EXPECT_EQ(false_inliers, 0U);
  EXPECT_GE(est.inlier_indices.size(), static_cast<std::size_t>(0.97 * true_inliers));
  EXPECT_LE(est.inlier_indices.size(), true_inliers);
  EXPECT_GE(est.ransac.inliers, static_cast<std::uint32_t>(0.9 * true_inliers));
  EXPECT_LE(est.ransac.inliers, true_inliers);
  // Per-view RMSE of Gaussian noise σ on the current observations plus the triangulation error.
  EXPECT_GT(est.rmse_px, 0.1);
  EXPECT_LT(est.rmse_px, 1.0);
  EXPECT_GT(est.gn_iterations, 0U);
}

INSTANTIATE_TEST_SUITE_P(Outliers, RansacRecovers,
                         ::testing::Values(Case{"mvsec", 0.0}, Case{"mvsec", 0.3}, Case{"mvsec", 0.6},
                                           Case{"dsec", 0.0}, Case{"dsec", 0.3}, Case{"dsec", 0.6}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.rig) + "_" +
                                  std::to_string(static_cast<int>(param_info.param.outlier_ratio * 100)) + "pct";
                         });

// Without noise every true inlier is exact: the motion is recovered to rounding, despite 60 % outliers.
TEST(Ransac, ExactOnNoiseFreeData) {
  for (const bool dsec : {false, true}) {
    test::PoseProblemOptions o = dsec ? test::dsec_like(100, 0.6) : test::mvsec_like(100, 0.6);
    o.noise_px = 0.0;
    const test::PoseProblem p = test::make_pose_problem(o);
    Rng rng = Rng::derive(0, "ransac", 0);
    const MotionEstimate est = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, SE3());
    ASSERT_EQ(est.status, EstimateStatus::Ok);
    EXPECT_THAT(est.T_cur_prev, SE3Near(p.T_cur_prev, 1e-9, 1e-10));
    EXPECT_EQ(est.inlier_indices.size(), 100U - p.num_outliers);
    EXPECT_LT(est.rmse_px, 1e-6);
  }
}

TEST(Ransac, SameSeedSameResult) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(100, 0.3));
  Rng a = Rng::derive(5, "ransac", 3);
  Rng b = Rng::derive(5, "ransac", 3);
  const MotionEstimate ea = estimate_motion(p.quads, p.camera, EstimationConfig{}, a, SE3());
  const MotionEstimate eb = estimate_motion(p.quads, p.camera, EstimationConfig{}, b, SE3());
  EXPECT_EQ(ea.T_cur_prev.matrix(), eb.T_cur_prev.matrix());
  EXPECT_EQ(ea.inlier_indices, eb.inlier_indices);
  EXPECT_EQ(ea.ransac.chosen_samples, eb.ransac.chosen_samples);
  EXPECT_EQ(ea.rmse_px, eb.rmse_px);
  EXPECT_EQ(a, b) << "the generator must have advanced identically";
}

// Another seed draws other samples, yet the estimate stays within the accuracy bounds.
TEST(Ransac, DifferentSeedChangesSamplesNotResult) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(100, 0.3));
  std::set<std::array<std::uint32_t, 3>> samples;
  for (std::uint64_t seed = 0; seed < 4; ++seed) {
    Rng rng = Rng::derive(seed, "ransac", 0);
    const MotionEstimate est = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, SE3());
    ASSERT_EQ(est.status, EstimateStatus::Ok);
    ASSERT_EQ(est.ransac.chosen_samples.size(), 1U);
    samples.insert(est.ransac.chosen_samples[0]);
    EXPECT_THAT(est.T_cur_prev, SE3Near(p.T_cur_prev, max_translation_err_m(p.T_cur_prev), kMaxRotationErrRad))
        << "seed " << seed;
  }
  EXPECT_EQ(samples.size(), 4U) << "the seed does not reach the RANSAC draws";
}

// A prior close to the motion gives the same answer as the identity prior.
TEST(Ransac, PriorDoesNotChangeTheAnswer) {
  const test::PoseProblem p = test::make_pose_problem(test::dsec_like(100, 0.3));
  Rng a = Rng::derive(1, "ransac", 0);
  Rng b = Rng::derive(1, "ransac", 0);
  const SE3 prior = SE3::exp((Vec6() << 0.01, 0.0, 0.02, 0.0, 0.01, 0.0).finished()) * p.T_cur_prev;
  const MotionEstimate e0 = estimate_motion(p.quads, p.camera, EstimationConfig{}, a, SE3());
  const MotionEstimate e1 = estimate_motion(p.quads, p.camera, EstimationConfig{}, b, prior);
  ASSERT_TRUE(e0.ok());
  ASSERT_TRUE(e1.ok());
  EXPECT_THAT(e1.T_cur_prev, SE3Near(e0.T_cur_prev, 1e-6, 1e-7));
}

// On a pool (2 threads) the same estimate as in the calling thread, bit for bit, with few matches
// (counted in the calling thread) and with more than kParallelRansacPoints (solved and counted on the
// pool); with the fixed iteration count and with the adaptive stop.
TEST(Ransac, APoolGivesTheSameEstimate) {
  ThreadPool pool(2);
  for (const int quads : {150, 4000}) {
    for (const double confidence : {0.0, 0.999}) {
      EstimationConfig config;
      config.ransac.confidence = confidence;
      const test::PoseProblem p = test::make_pose_problem(test::dsec_like(quads, 0.4));
      Rng a = Rng::derive(4, "ransac", 1);
      Rng b = Rng::derive(4, "ransac", 1);
      const MotionEstimate alone = estimate_motion(p.quads, p.camera, config, a, SE3());
      const MotionEstimate pooled = estimate_motion(p.quads, p.camera, config, b, SE3(), &pool);
      ASSERT_TRUE(alone.ok()) << quads;
      EXPECT_EQ(pooled.T_cur_prev.matrix(), alone.T_cur_prev.matrix()) << quads << " " << confidence;
      EXPECT_EQ(pooled.inlier_indices, alone.inlier_indices);
      EXPECT_EQ(pooled.ransac.hypotheses, alone.ransac.hypotheses);
      EXPECT_EQ(pooled.ransac.chosen_samples, alone.ransac.chosen_samples);
      EXPECT_EQ(a, b);
    }
  }
}

// Adaptive stop: fewer hypotheses on easy data, the same answer, still deterministic; with many
// outliers it needs more draws than with few.
TEST(Ransac, ConfidenceStopsEarlyWithTheSameAnswer) {
  EstimationConfig adaptive;
  adaptive.ransac.confidence = 0.999;
  std::uint32_t hyp_few_outliers = 0;
  for (const double outliers : {0.0, 0.3, 0.6}) {
    const test::PoseProblem p = test::make_pose_problem(test::dsec_like(150, outliers));
    Rng a = Rng::derive(2, "ransac", 0);
    Rng b = Rng::derive(2, "ransac", 0);
    const MotionEstimate full = estimate_motion(p.quads, p.camera, EstimationConfig{}, a, SE3());
    const MotionEstimate fast = estimate_motion(p.quads, p.camera, adaptive, b, SE3());
    ASSERT_TRUE(full.ok());
    ASSERT_TRUE(fast.ok());
    EXPECT_THAT(fast.T_cur_prev, SE3Near(full.T_cur_prev, 1e-6, 1e-7)) << outliers;
    EXPECT_EQ(fast.inlier_indices, full.inlier_indices);
    EXPECT_EQ(full.ransac.hypotheses, 200U);
    EXPECT_LT(fast.ransac.hypotheses, 200U) << outliers;
    // With w the true inlier ratio, 1 - (1 - w³)^k >= 0.999 needs k >= 7 (w = 0.7) or 107 (w = 0.4).
    if (outliers == 0.0) hyp_few_outliers = fast.ransac.hypotheses;
    if (outliers == 0.6) {
      EXPECT_GT(fast.ransac.hypotheses, hyp_few_outliers);
    }
    Rng c = Rng::derive(2, "ransac", 0);
    const MotionEstimate again = estimate_motion(p.quads, p.camera, adaptive, c, SE3());
    EXPECT_EQ(again.ransac.hypotheses, fast.ransac.hypotheses);
    EXPECT_EQ(again.T_cur_prev.matrix(), fast.T_cur_prev.matrix());
  }
}

// The rng is advanced by exactly the draws of the hypotheses used, also when the adaptive stop
// falls inside a batch of hypotheses solved together: replaying that many 3-point draws on a copy
// of the initial state ends in the same state. Fewer iterations than a batch, too.
TEST(Ransac, RngAdvancesByTheUsedDrawsOnly) {
  int stops_inside_a_batch = 0;
  for (const int iterations : {200, 5, 13}) {
    for (const double confidence : {0.0, 0.9, 0.999}) {
      for (const double outliers : {0.0, 0.3, 0.6}) {
        const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(80, outliers));
        EstimationConfig config;
        config.ransac.iterations = iterations;
        config.ransac.confidence = confidence;
        Rng rng = Rng::derive(4, "ransac", 1);
        Rng replay = rng;
        const MotionEstimate est = estimate_motion(p.quads, p.camera, config, rng, SE3());
        ASSERT_TRUE(est.ok());
        const auto n = est.usable_quads;
        for (std::uint32_t k = 0; k < est.ransac.hypotheses; ++k) {
          const std::uint32_t s0 = replay.uniform_index(n);
          std::uint32_t s1 = 0;
          do {
            s1 = replay.uniform_index(n);
          } while (s1 == s0);
          std::uint32_t s2 = 0;
          do {
            s2 = replay.uniform_index(n);
          } while (s2 == s0 || s2 == s1);
        }
        EXPECT_TRUE(rng == replay) << iterations << " " << confidence << " " << outliers;
        if (confidence == 0.0) {
          EXPECT_EQ(est.ransac.hypotheses, static_cast<std::uint32_t>(iterations));
        }
        stops_inside_a_batch +=
            est.ransac.hypotheses % 8 != 0 && est.ransac.hypotheses < static_cast<std::uint32_t>(iterations);
      }
    }
  }
  EXPECT_GT(stops_inside_a_batch, 0);
}

// Hovering: no motion gives (nearly) no motion, never a drift of the noise's making.
TEST(Ransac, ZeroMotion) {
  for (const bool dsec : {false, true}) {
    test::PoseProblemOptions o = dsec ? test::dsec_like(80, 0.3) : test::mvsec_like(80, 0.3);
    o.T_cur_prev = SE3();
    const test::PoseProblem p = test::make_pose_problem(o);
    Rng rng = Rng::derive(0, "ransac", 9);
    const MotionEstimate est = estimate_motion(p.quads, p.camera, kMotionOnly, rng, SE3());
    ASSERT_TRUE(est.ok());
    const Bounds b = bounds_for(dsec, SE3());
    EXPECT_THAT(est.T_cur_prev, SE3Near(SE3(), b.translation_m, b.rotation_rad));
    EXPECT_THAT(est.T_cur_prev, SE3Near(oracle_estimate(p, kMotionOnly), 1e-6, 1e-7));
  }
}

TEST(Ransac, StatusNames) {
  EXPECT_EQ(status_name(EstimateStatus::Ok), "ok");
  EXPECT_EQ(status_name(EstimateStatus::TooFewMatches), "too_few_matches");
  EXPECT_EQ(status_name(EstimateStatus::TooFewInliers), "too_few_inliers");
  EXPECT_EQ(status_name(EstimateStatus::SolverFailed), "solver_failed");
}

// --- Degenerate input: a failure status and a finite pose (the prior), never NaN.

void expect_failure(const MotionEstimate& est, EstimateStatus expected, const SE3& prior) {
  EXPECT_EQ(est.status, expected) << status_name(est.status);
  EXPECT_FALSE(est.ok());
  EXPECT_TRUE(test::is_finite_pose(est.T_cur_prev));
  EXPECT_THAT(est.T_cur_prev, SE3Near(prior, 0.0, 0.0));
  EXPECT_TRUE(std::isfinite(est.rmse_px));
}

const SE3 kPrior = SE3::exp((Vec6() << 0.01, 0.02, 0.03, 0.001, 0.002, 0.003).finished());

TEST(RansacDegenerate, NoQuads) {
  Rng rng(1);
  const RectifiedStereoCamera cam{226.0, 172.5, 129.5, 0.1};
  const MotionEstimate est = estimate_motion({}, cam, EstimationConfig{}, rng, kPrior);
  expect_failure(est, EstimateStatus::TooFewMatches, kPrior);
  EXPECT_EQ(est.ransac.hypotheses, 0U);
  EXPECT_TRUE(est.ransac.chosen_samples.empty());
}

TEST(RansacDegenerate, FewerQuadsThanNeeded) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(20, 0.0));
  EstimationConfig config;
  for (const std::size_t n : {1U, 2U, 5U}) {  // below 3, and below min_inliers = 6
    const std::vector<QuadMatch> few(p.quads.begin(), p.quads.begin() + static_cast<std::ptrdiff_t>(n));
    Rng rng(1);
    expect_failure(estimate_motion(few, p.camera, config, rng, kPrior), EstimateStatus::TooFewMatches, kPrior);
  }
  // With min_inliers = 3, three exact quads give a pose.
  config.ransac.min_inliers = 3;
  const std::vector<QuadMatch> three(p.quads.begin(), p.quads.begin() + 3);
  Rng rng(1);
  EXPECT_EQ(estimate_motion(three, p.camera, config, rng, kPrior).status, EstimateStatus::Ok);
}

TEST(RansacDegenerate, AllPointsAtInfinity) {
  test::PoseProblem p = test::make_pose_problem(test::mvsec_like(50, 0.0));
  for (QuadMatch& q : p.quads) q.prev_right = q.prev_left;  // zero disparity
  Rng rng(1);
  const MotionEstimate est = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, kPrior);
  expect_failure(est, EstimateStatus::TooFewMatches, kPrior);
  EXPECT_EQ(est.usable_quads, 0U);
}

TEST(RansacDegenerate, NonFiniteQuadsAreSkipped) {
  test::PoseProblem p = test::make_pose_problem(test::mvsec_like(60, 0.0));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  p.quads[0].cur_left.x() = nan;
  p.quads[1].prev_right.y() = std::numeric_limits<double>::infinity();
  p.quads[2].cur_right = Vec2(nan, nan);
  Rng rng(1);
  const MotionEstimate est = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, SE3());
  ASSERT_EQ(est.status, EstimateStatus::Ok);
  EXPECT_EQ(est.usable_quads, 57U);
  for (const auto i : est.inlier_indices) EXPECT_GE(i, 3U);
  EXPECT_THAT(est.T_cur_prev, SE3Near(p.T_cur_prev, max_translation_err_m(p.T_cur_prev), kMaxRotationErrRad));
}

TEST(RansacDegenerate, CollinearPoints) {
  const SE3 T_true = test::mvsec_like(1, 0.0).T_cur_prev;
  const RectifiedStereoCamera cam{226.0, 172.5, 129.5, 0.1};
  std::vector<QuadMatch> quads;
  for (int i = 0; i < 30; ++i) {
    const Vec3 X = Vec3(-0.8, 0.3, 2.0) + 0.05 * i * Vec3(1.0, -0.2, 0.6);
    QuadMatch q;
    q.prev_left = cam.project_left(X);
    q.prev_right = cam.project_right(X);
    q.cur_left = cam.project_left(T_true * X);
    q.cur_right = cam.project_right(T_true * X);
    quads.push_back(q);
  }
  Rng rng(1);
  const MotionEstimate est = estimate_motion(quads, cam, EstimationConfig{}, rng, kPrior);
  expect_failure(est, EstimateStatus::SolverFailed, kPrior);
  EXPECT_EQ(est.ransac.hypotheses, 200U);
  EXPECT_EQ(est.ransac.valid_hypotheses, 0U);
}

TEST(RansacDegenerate, NonFinitePriorGivesAFinitePose) {
  Rng rng(1);
  SE3 bad;
  bad.translation() = Vec3::Constant(std::numeric_limits<double>::quiet_NaN());
  const RectifiedStereoCamera cam{226.0, 172.5, 129.5, 0.1};
  const MotionEstimate est = estimate_motion({}, cam, EstimationConfig{}, rng, bad);
  expect_failure(est, EstimateStatus::TooFewMatches, SE3());
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(60, 0.0));
  const MotionEstimate ok = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, bad);
  ASSERT_EQ(ok.status, EstimateStatus::Ok);
  EXPECT_THAT(ok.T_cur_prev, SE3Near(p.T_cur_prev, max_translation_err_m(p.T_cur_prev), kMaxRotationErrRad));
}

// Pure mismatches: every hypothesis fits its own 3 quads and hardly anything else.
TEST(RansacDegenerate, AllOutliersFail) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(80, 1.0));
  Rng rng(3);
  const MotionEstimate est = estimate_motion(p.quads, p.camera, EstimationConfig{}, rng, kPrior);
  expect_failure(est, EstimateStatus::TooFewInliers, kPrior);
  EXPECT_LT(est.ransac.inliers, 6U);
  EXPECT_EQ(est.ransac.chosen_samples.size(), 1U);
}

}  // namespace
}  // namespace esvo::estimation
