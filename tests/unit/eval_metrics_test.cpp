// Metric properties on synthetic trajectories: alignment recovery, ATE under noise, zero relative
// error for identical trajectories, association edge cases, the fast end search equal to rpg's scan,
// numpy statistics semantics.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/eval/evaluate.hpp"

namespace esvo::eval {
namespace {

constexpr std::int64_t kNsPerS = 1'000'000'000;

// A smooth 3-D trajectory (figure-eight-ish with height change and turning camera), 100 Hz.
io::Trajectory make_trajectory(std::size_t n, std::int64_t t0_ns = 1000 * kNsPerS, std::int64_t dt_ns = 10'000'000) {
  io::Trajectory tr;
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 0.01;
    const Vec3 p(3.0 * std::sin(0.3 * t), 2.0 * std::sin(0.6 * t), 0.5 * std::cos(0.2 * t) + 0.1 * t);
    const SO3 R = SO3::exp(Vec3(0.1 * std::sin(0.5 * t), 0.2 * std::cos(0.3 * t), 0.4 * t));
    tr.t_ns.push_back(t0_ns + static_cast<std::int64_t>(i) * dt_ns);
    tr.poses.emplace_back(R, p);
  }
  return tr;
}

EvalOptions no_crop(Alignment a) {
  EvalOptions o;
  o.alignment = a;
  o.crop_to_estimate_span = false;
  return o;
}

TEST(Alignment, KnownSim3IsRecoveredUnderSim3AndNotUnderSe3) {
  const io::Trajectory gt = make_trajectory(2000);
  const double s = 0.37;
  const SO3 R = SO3::exp(Vec3(0.3, -0.5, 1.2));
  const Vec3 t(4.0, -2.0, 0.7);
  // estimate = world similarity⁻¹ applied to gt, so that gt = s R est + t.
  io::Trajectory est = gt;
  for (auto& T : est.poses) {
    T = SE3(R.inverse() * T.so3(), (R.inverse() * (T.translation() - t)) / s);
  }
  const EvaluationResult sim3 = evaluate(est, gt, no_crop(Alignment::Sim3));
  EXPECT_NEAR(sim3.transform.scale, s, 1e-9);
  EXPECT_NEAR((sim3.transform.R_ref_est - R.matrix()).norm(), 0.0, 1e-9);
  EXPECT_NEAR((sim3.transform.t_ref_est - t).norm(), 0.0, 1e-9);
  EXPECT_LT(sim3.ate.trans.rmse, 1e-9);
  EXPECT_LT(sim3.ate.rot.rmse, 1e-6);
  // Relative errors use the unaligned estimate with the translation scaled by s: zero as well.
  for (const auto& rel : sim3.relative) {
    ASSERT_GT(rel.trans.num_samples, 0u);
    EXPECT_LT(rel.trans.max, 1e-9);
  }

  const EvaluationResult se3 = evaluate(est, gt, no_crop(Alignment::Se3));
  EXPECT_EQ(se3.transform.scale, 1.0);
  EXPECT_GT(se3.ate.trans.rmse, 0.5);  // a scale error of 0.37 on a metres-sized path cannot vanish
  EXPECT_GT(se3.relative.front().trans_perc.rmse, 10.0);
}

TEST(Alignment, Se3RecoversARigidTransformAndPosYawAYaw) {
  const io::Trajectory gt = make_trajectory(1500);
  const SO3 Rz = SO3::exp(Vec3(0.0, 0.0, 0.8));
  const Vec3 t(1.0, 2.0, 3.0);
  io::Trajectory est = gt;
  for (auto& T : est.poses) T = SE3(Rz.inverse() * T.so3(), Rz.inverse() * (T.translation() - t));
  for (const Alignment a : {Alignment::Se3, Alignment::PosYaw}) {
    const EvaluationResult r = evaluate(est, gt, no_crop(a));
    EXPECT_LT(r.ate.trans.rmse, 1e-9);
    EXPECT_NEAR((r.transform.R_ref_est - Rz.matrix()).norm(), 0.0, 1e-9);
  }
  // One frame: se3 and posyaw use the first pose only and still recover this exact transform.
  for (const Alignment a : {Alignment::Se3, Alignment::PosYaw}) {
    EvalOptions o = no_crop(a);
    o.align_frames = 1;
    const EvaluationResult r = evaluate(est, gt, o);
    EXPECT_EQ(r.transform.frames_used, 1);
    EXPECT_LT(r.ate.trans.rmse, 1e-9);
  }
  EvalOptions bad = no_crop(Alignment::Sim3);
  bad.align_frames = 1;
  EXPECT_THROW((void)evaluate(est, gt, bad), ConfigError);
  // none: the untransformed estimate is compared as is.
  const EvaluationResult none = evaluate(est, gt, no_crop(Alignment::None));
  EXPECT_GT(none.ate.trans.rmse, 1.0);
}

TEST(Ate, GaussianPositionNoiseGivesSigmaTimesSqrt3) {
  const io::Trajectory gt = make_trajectory(20000);
  const double sigma = 0.05;
  Rng rng = Rng::derive(7, "eval_test_noise");
  io::Trajectory est = gt;
  for (auto& T : est.poses) {
    T.translation() += sigma * Vec3(rng.normal(), rng.normal(), rng.normal());
  }
  const EvaluationResult r = evaluate(est, gt, no_crop(Alignment::Se3));
  // RMSE of a 3-D isotropic Gaussian is σ√3; with 20 000 samples its relative spread is ~0.4 %.
  EXPECT_NEAR(r.ate.trans.rmse, sigma * std::sqrt(3.0), 0.02 * sigma * std::sqrt(3.0));
  // Rotations are untouched: only the alignment's rotation, fitted to noisy positions, shows.
  EXPECT_LT(r.ate.rot.max, 0.05);
}

TEST(Relative, IdenticalTrajectoriesGiveZeroRelativeError) {
  const io::Trajectory gt = make_trajectory(3000);
  const EvaluationResult r = evaluate(gt, gt, no_crop(Alignment::Se3));
  ASSERT_EQ(r.relative.size(), 5u);
  for (const auto& rel : r.relative) {
    ASSERT_GT(rel.trans.num_samples, 1u);
    EXPECT_LT(rel.trans.max, 1e-12);
    EXPECT_LT(rel.rot.max, 1e-4);  // arccos near 1 resolves ~1e-6 rad
    EXPECT_LT(rel.yaw.max, 1e-4);
    EXPECT_LT(rel.gravity.max, 1e-4);
  }
  EXPECT_LT(r.paper.t_pct, 1e-9);
  EXPECT_LT(r.rpe.trans_cm_per_s, 1e-9);
  EXPECT_NEAR(r.path_length.ratio, 1.0, 1e-12);
  EXPECT_EQ(r.paper.lengths_used, 5);
}

TEST(Relative, LengthsAreTruncatedPercentagesOfTheReferencePath) {
  const io::Trajectory gt = make_trajectory(3000);
  const EvaluationResult r = evaluate(gt, gt, no_crop(Alignment::Se3));
  for (std::size_t k = 0; k < 5; ++k) {
    const double pct = 0.1 * static_cast<double>(k + 1);
    EXPECT_EQ(r.relative[k].length_m, std::trunc(pct * r.reference_length_m * 100.0) / 100.0);
  }
}

TEST(Relative, LengthWithoutSamplesIsAllZerosAndExcludedFromThePaperFigure) {
  const io::Trajectory gt = make_trajectory(1000);
  EvalOptions o = no_crop(Alignment::Se3);
  o.relative_lengths_m = {1.0, 1000.0};
  const EvaluationResult r = evaluate(gt, gt, o);
  const RelativeError& empty = r.relative[1];
  EXPECT_EQ(empty.trans.num_samples, 0u);
  EXPECT_EQ(empty.trans_perc.rmse, 0.0);
  EXPECT_EQ(empty.rot_deg_per_m.max, 0.0);
  EXPECT_EQ(r.paper.lengths_used, 1);
}

// rpg's O(N²) scan, verbatim semantics, for comparison.
std::vector<std::size_t> brute_force_comparisons(const std::vector<double>& d, double L, double max_diff) {
  std::vector<std::size_t> out;
  for (std::size_t idx = 0; idx < d.size(); ++idx) {
    long best = -1;
    double error = max_diff;
    for (std::size_t i = idx; i < d.size(); ++i) {
      if (std::abs(d[i] - (d[idx] + L)) < error) {
        best = static_cast<long>(i);
        error = std::abs(d[i] - (d[idx] + L));
      }
    }
    if (best != -1) out.push_back(static_cast<std::size_t>(best));
  }
  return out;
}

TEST(Relative, FastEndSearchEqualsRpgScanIncludingTiesPlateausAndGaps) {
  Rng rng = Rng::derive(3, "eval_test_distances");
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<double> d{0.0};
    const std::size_t n = 2 + rng.uniform_index(300);
    for (std::size_t k = 1; k < n; ++k) {
      const double u = rng.uniform01();
      // plateaus (0), quantised steps (ties), occasional gaps, smooth steps
      double step = u < 0.2    ? 0.0
                    : u < 0.6  ? 0.25 * static_cast<double>(1 + rng.uniform_index(3))
                    : u < 0.65 ? 5.0
                               : rng.uniform(0.0, 0.5);
      d.push_back(d.back() + step);
    }
    const double L = trial % 3 == 0 ? 1.0 : rng.uniform(0.1, 10.0);
    ASSERT_EQ(comparison_indices_length(d, L, 0.2 * L), brute_force_comparisons(d, L, 0.2 * L)) << "trial " << trial;
  }
}

TEST(Association, GreedySmallestDifferenceFirstOneToOne) {
  // estimate at 0, 10 ms, 20 ms; reference at 4 ms and 9 ms (both close to estimate 1), 30 ms.
  const std::vector<std::int64_t> est{0, 10'000'000, 20'000'000};
  const std::vector<std::int64_t> ref{4'000'000, 9'000'000, 30'000'000};
  const auto m = associate(est, ref, 0.02);
  // candidates by |Δt|: (1,ref9ms)=1ms, (0,ref4ms)=4ms, (1,ref4ms)=6ms, (2,ref9ms)=11ms, (2,ref30)=10ms...
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(m[0], (IndexPair{0, 0}));
  EXPECT_EQ(m[1], (IndexPair{1, 1}));
  EXPECT_EQ(m[2], (IndexPair{2, 2}));
}

TEST(Association, ToleranceIsStrictAndEachIndexUsedOnce) {
  const std::vector<std::int64_t> est{1000 * kNsPerS};
  EXPECT_TRUE(associate(est, std::vector<std::int64_t>{1000 * kNsPerS + 30'000'000}, 0.02).empty());
  // Two estimates competing for one reference: the closer one wins, the other stays unmatched.
  const std::vector<std::int64_t> est2{0, 5'000'000};
  const auto m = associate(est2, std::vector<std::int64_t>{4'000'000}, 0.02);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (IndexPair{1, 0}));
  // Unsorted reference file: indices refer to file order.
  const auto u =
      associate(std::vector<std::int64_t>{10, 1'000'000'000}, std::vector<std::int64_t>{1'000'000'001, 11}, 0.02);
  ASSERT_EQ(u.size(), 2u);
  EXPECT_EQ(u[0], (IndexPair{0, 1}));
  EXPECT_EQ(u[1], (IndexPair{1, 0}));
  EXPECT_TRUE(associate(std::vector<std::int64_t>{}, std::vector<std::int64_t>{1}, 0.02).empty());
}

TEST(Association, TieBreaksByEstimateThenReferenceIndex) {
  // Reference exactly between two estimates: equal |Δt|, the lower estimate index wins.
  const auto m = associate(std::vector<std::int64_t>{0, 10'000'000}, std::vector<std::int64_t>{5'000'000}, 0.02);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0], (IndexPair{0, 0}));
}

TEST(Evaluate, NoAssociationIsADataErrorAndCropToEstimateSpanApplies) {
  const io::Trajectory gt = make_trajectory(1000);
  io::Trajectory est = gt;
  for (auto& t : est.t_ns) t += 100 * kNsPerS;
  EXPECT_THROW((void)evaluate(est, gt, no_crop(Alignment::Se3)), DataError);

  // Estimate covering the middle third: crop keeps matched pairs in its span and shortens the path.
  io::Trajectory mid;
  for (std::size_t k = 300; k < 600; ++k) {
    mid.t_ns.push_back(gt.t_ns[k]);
    mid.poses.push_back(gt.poses[k]);
  }
  EvalOptions crop;
  const EvaluationResult r = evaluate(mid, gt, crop);
  EXPECT_EQ(r.evaluated.size(), 300u);
  EXPECT_EQ(*r.start_ns, gt.t_ns[300]);
  EXPECT_EQ(*r.end_ns, gt.t_ns[599]);
  EXPECT_NEAR(r.reference_length_m, r.path_length.reference_m, 1e-12);
  const EvaluationResult full = evaluate(mid, gt, no_crop(Alignment::Se3));
  EXPECT_GT(full.reference_length_m, 2.0 * r.reference_length_m);
}

TEST(Evaluate, RefExtrinsicIsAppliedAsTworldCamTimesTrefCamInverse) {
  const io::Trajectory body = make_trajectory(1500);  // T_world_ref
  const SE3 T_ref_cam(SO3::exp(Vec3(0.1, -0.2, 0.3)), Vec3(0.2, 0.05, -0.1));
  io::Trajectory cam = body;
  for (auto& T : cam.poses) T = T * T_ref_cam;  // T_world_cam = T_world_ref · T_ref_cam
  EvalOptions o = no_crop(Alignment::None);
  o.T_ref_cam = T_ref_cam;
  const EvaluationResult r = evaluate(cam, body, o);
  EXPECT_LT(r.ate.trans.max, 1e-9);
  EXPECT_LT(r.relative.front().trans.max, 1e-9);
  // Without the extrinsic the lever arm shows up in the relative errors.
  const EvaluationResult wrong = evaluate(cam, body, no_crop(Alignment::Se3));
  EXPECT_GT(wrong.relative.front().trans.rmse, 1e-3);
}

TEST(Evaluate, InterpolatedLowRateReferenceAssociatesEveryEstimate) {
  const io::Trajectory est = make_trajectory(1000);  // 100 Hz, shifted by 3 ms
  io::Trajectory shifted = est;
  for (auto& t : shifted.t_ns) t += 3'000'000;
  io::Trajectory ref5hz;
  for (std::size_t k = 0; k < est.size(); k += 20) {
    ref5hz.t_ns.push_back(est.t_ns[k]);
    ref5hz.poses.push_back(est.poses[k]);
  }
  EvalOptions o = no_crop(Alignment::Se3);
  const EvaluationResult plain = evaluate(shifted, ref5hz, o);
  o.interpolate_reference = true;
  const EvaluationResult interp = evaluate(shifted, ref5hz, o);
  EXPECT_EQ(plain.evaluated.size(), ref5hz.size() - 0);
  EXPECT_GT(interp.evaluated.size(), 900u);
  EXPECT_TRUE(interp.reference_interpolated);
}

TEST(Statistics, NumpySemantics) {
  const std::vector<double> v{3.0, 1.0, 2.0, 10.0};
  const Stats s = compute_statistics(v);
  EXPECT_EQ(s.num_samples, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 4.0);
  EXPECT_DOUBLE_EQ(s.median, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt((1.0 + 9.0 + 4.0 + 36.0) / 4.0));  // population std
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(114.0 / 4.0));
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 10.0);
  EXPECT_DOUBLE_EQ(compute_statistics(std::vector<double>{5.0, 1.0, 3.0}).median, 3.0);

  const double inf = std::numeric_limits<double>::infinity();
  const Stats si = compute_statistics(std::vector<double>{1.0, inf, 2.0});
  EXPECT_EQ(si.rmse, inf);
  EXPECT_EQ(si.mean, inf);
  EXPECT_TRUE(std::isnan(si.std));
  EXPECT_EQ(si.min, 1.0);
  EXPECT_EQ(si.max, inf);
  EXPECT_EQ(si.median, 2.0);

  const Stats sn = compute_statistics(std::vector<double>{1.0, std::nan(""), 2.0});
  EXPECT_TRUE(std::isnan(sn.min) && std::isnan(sn.max) && std::isnan(sn.median) && std::isnan(sn.mean));

  const Stats e = compute_statistics(std::vector<double>{});
  EXPECT_EQ(e.num_samples, 0u);
  EXPECT_EQ(e.rmse, 0.0);
  EXPECT_EQ(e.max, 0.0);
}

TEST(Ate, ScaleQuirkGivesInfForAReferenceAtTheOrigin) {
  io::Trajectory gt = make_trajectory(500);
  gt.poses[0].translation() = Vec3::Zero();
  io::Trajectory est = gt;
  est.poses[0].translation() = Vec3(0.01, 0.0, 0.0);
  const EvaluationResult r = evaluate(est, gt, no_crop(Alignment::None));
  EXPECT_EQ(r.ate.scale_pct[0], std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.ate.scale.max, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(r.ate.scale.std));
}

TEST(Logmap, RpgAngleMatchesTheGeodesicAngle) {
  for (const double angle : {1e-9, 1e-4, 0.3, 1.5, 3.0, std::numbers::pi - 1e-6}) {
    const Mat3 R = SO3::exp(angle * Vec3(1.0, 2.0, -0.5).normalized()).matrix();
    EXPECT_NEAR(rpg_logmap_angle(R), angle, 1e-6 * std::max(1.0, angle)) << angle;
  }
}

}  // namespace
}  // namespace esvo::eval
