#include "esvo/estimation/motion_estimator.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/thread_pool.hpp"
#include "esvo/estimation/hypothesis_lanes.hpp"
#include "esvo/estimation/inlier_count.hpp"
#include "esvo/estimation/pose_solver.hpp"
#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {
namespace {

bool is_finite(const SE3& T) noexcept {
  return T.translation().allFinite() && T.so3().quaternion().coeffs().allFinite();
}

// Indices (into the points) of the inliers of T, into `out` (cleared first).
void collect_inliers(const StereoPointsSoA& soa, const RectifiedStereoCamera& camera, const SE3& T, double threshold_sq,
                     std::vector<std::uint32_t>* out) {
  estimation::collect_inliers(soa, camera, T.rotation_matrix(), T.translation(), threshold_sq, out);
}

void gather(std::span<const StereoPoint> points, const std::vector<std::uint32_t>& indices,
            std::vector<StereoPoint>* out) {
  out->clear();
  for (const std::uint32_t i : indices) out->push_back(points[i]);
}

}  // namespace

std::string_view status_name(EstimateStatus s) noexcept {
  switch (s) {
    case EstimateStatus::Ok:
      return "ok";
    case EstimateStatus::TooFewMatches:
      return "too_few_matches";
    case EstimateStatus::TooFewInliers:
      return "too_few_inliers";
    case EstimateStatus::SolverFailed:
      return "solver_failed";
  }
  return "?";
}

namespace {

// Three distinct indices below n, drawn in this order (the sample's draw order is part of the
// seeded sequence: no result may depend on how the hypotheses are batched).
std::array<std::uint32_t, 3> draw_sample(Rng& rng, std::uint32_t n) {
  std::array<std::uint32_t, 3> s{};
  s[0] = rng.uniform_index(n);
  do {
    s[1] = rng.uniform_index(n);
  } while (s[1] == s[0]);
  do {
    s[2] = rng.uniform_index(n);
  } while (s[2] == s[0] || s[2] == s[1]);
  return s;
}

// Hypotheses needed for an all-inlier sample with the configured probability (log_miss =
// log(1 - confidence)), given the best inlier count so far; `needed` unchanged when none is inlier.
double hypotheses_needed(std::uint32_t inliers, std::uint32_t n, double log_miss, double needed) {
  const double w = static_cast<double>(inliers) / static_cast<double>(n);
  const double p_good = w * w * w;
  if (p_good >= 1.0) return 1.0;
  if (p_good > 0.0) return std::ceil(log_miss / std::log1p(-p_good));
  return needed;
}

struct RansacBest {
  bool found = false;
  std::uint32_t inliers = 0;
  SE3 T;
  std::array<std::uint32_t, 3> sample{};  // quad indices of the best hypothesis' sample
};

// Matches from which a chunk of RANSAC hypotheses is solved and counted on the pool (fewer: in the
// calling thread, where the count may stop early).
constexpr std::uint32_t kParallelRansacPoints = 2000;

// 3-point hypotheses from the prior; the one with the most inliers (the first on ties).
// The hypotheses are drawn and solved in chunks (solve_pose3_lanes: bit-identical to solve_pose on
// each sample), then scored in draw order exactly as one at a time. With the adaptive stop a chunk
// may draw samples the sequential loop would not have: the rng is then rewound to its state after
// the last hypothesis used (smaller chunks then bound the solves wasted on unused draws).
// With a pool and at least kParallelRansacPoints matches, a chunk's hypotheses are solved and their
// inliers counted (exactly: no early exit, which only ever decides "cannot beat the best") in
// parallel groups of kHypothesisLanes; the scoring below then reads those counts in draw order, so
// the winner and the count are the same.
RansacBest run_ransac(const std::vector<StereoPoint>& points, const StereoPointsSoA& soa,
                      const RectifiedStereoCamera& camera, const RansacConfig& config, const SE3& prior,
                      double threshold_sq, Rng& rng, RansacReport* report, ThreadPool* pool) {
  const auto n = static_cast<std::uint32_t>(points.size());
  RansacBest best;
  best.T = prior;
  const double log_miss = config.confidence > 0.0 ? std::log(1.0 - config.confidence) : 0.0;
  double needed = static_cast<double>(config.iterations);
  const std::size_t chunk = config.confidence > 0.0 ? 2 * kHypothesisLanes : 8 * kHypothesisLanes;
  std::vector<std::array<std::uint32_t, 3>> drawn(chunk);
  std::vector<std::array<const StereoPoint*, 3>> batch(chunk);
  std::vector<Rng> rng_after(chunk, rng);
  std::vector<SolverResult> hyps(chunk);
  // A fork-join costs a thread's wake-up (~10 us): worth it only for a chunk with many points to count.
  const bool parallel = pool != nullptr && pool->size() > 1 && n >= kParallelRansacPoints;
  std::vector<std::uint32_t> counted(parallel ? chunk : 0);
  int k = 0;
  while (k < config.iterations && static_cast<double>(k) < needed) {
    const std::size_t count = std::min(chunk, static_cast<std::size_t>(config.iterations - k));
    for (std::size_t j = 0; j < count; ++j) {
      const std::array<std::uint32_t, 3>& s = drawn[j] = draw_sample(rng, n);
      batch[j] = {&points[s[0]], &points[s[1]], &points[s[2]]};
      rng_after[j] = rng;
    }
    if (parallel) {
      pool->parallel_for((count + kHypothesisLanes - 1) / kHypothesisLanes, [&](std::size_t g, int) {
        const std::size_t lo = g * kHypothesisLanes;
        const std::size_t m = std::min(kHypothesisLanes, count - lo);
        solve_pose3_lanes(std::span(batch.data() + lo, m), camera, prior, config.hypothesis_max_iterations,
                          config.hypothesis_convergence_step, hyps.data() + lo);
        for (std::size_t j = lo; j < lo + m; ++j) {
          const SolverResult& hyp = hyps[j];
          counted[j] = hyp.ok() ? count_inliers(soa, camera, hyp.T_cur_prev.rotation_matrix(),
                                                hyp.T_cur_prev.translation(), threshold_sq, 0)
                                : 0;
        }
      });
    } else {
      solve_pose3_lanes(std::span(batch.data(), count), camera, prior, config.hypothesis_max_iterations,
                        config.hypothesis_convergence_step, hyps.data());
    }
    for (std::size_t j = 0; j < count; ++j, ++k) {
      if (!(static_cast<double>(k) < needed)) {  // adaptive stop inside the chunk (j > 0 here)
        rng = rng_after[j - 1];
        break;
      }
      ++report->hypotheses;
      const SolverResult& hyp = hyps[j];
      if (!hyp.ok()) continue;
      ++report->valid_hypotheses;
      const std::uint32_t inl =
          parallel ? counted[j]
                   : count_inliers(soa, camera, hyp.T_cur_prev.rotation_matrix(), hyp.T_cur_prev.translation(),
                                   threshold_sq, best.found ? best.inliers : 0);
      if (best.found && inl <= best.inliers) continue;
      const std::array<std::uint32_t, 3>& s = drawn[j];
      best.found = true;
      best.inliers = inl;
      best.T = hyp.T_cur_prev;
      best.sample = {points[s[0]].quad_index, points[s[1]].quad_index, points[s[2]].quad_index};
      if (config.confidence > 0.0) needed = hypotheses_needed(best.inliers, n, log_miss, needed);
    }
  }
  return best;
}

// Gauss-Newton on the inliers of `T`, the inliers recomputed, Gauss-Newton again: the refined motion
// and its inliers in `inliers`, or the failure status.
EstimateStatus refine_on_inliers(const std::vector<StereoPoint>& points, const StereoPointsSoA& soa,
                                 const RectifiedStereoCamera& camera, const PoseSolverConfig& config,
                                 double threshold_sq, std::uint32_t min_inliers, SE3* T,
                                 std::vector<std::uint32_t>* inliers, MotionEstimate* est) {
  std::vector<StereoPoint> inlier_points;
  inlier_points.reserve(points.size());
  collect_inliers(soa, camera, *T, threshold_sq, inliers);
  for (int pass = 0; pass < 2; ++pass) {
    if (inliers->size() < min_inliers) return EstimateStatus::TooFewInliers;
    gather(points, *inliers, &inlier_points);
    const SolverResult refined = solve_pose(inlier_points, camera, *T, config.max_iterations, config.convergence_step);
    est->gn_iterations += refined.iterations;
    if (!refined.ok() || !is_finite(refined.T_cur_prev)) return EstimateStatus::SolverFailed;
    *T = refined.T_cur_prev;
    collect_inliers(soa, camera, *T, threshold_sq, inliers);
  }
  return inliers->size() < min_inliers ? EstimateStatus::TooFewInliers : EstimateStatus::Ok;
}

}  // namespace

MotionEstimate estimate_motion(const std::vector<QuadMatch>& quads, const RectifiedStereoCamera& camera,
                               const EstimationConfig& config, Rng& rng, const SE3& prior_T_cur_prev,
                               ThreadPool* pool) {
  MotionEstimate est;
  const SE3 prior = is_finite(prior_T_cur_prev) ? prior_T_cur_prev : SE3();
  est.T_cur_prev = prior;

  std::vector<StereoPoint> points;
  triangulate_quads(quads, camera, config.triangulation, &points);
  const auto n = static_cast<std::uint32_t>(points.size());
  est.usable_quads = n;
  const auto min_inliers = static_cast<std::uint32_t>(std::max(3, config.ransac.min_inliers));
  if (n < min_inliers) {
    est.status = EstimateStatus::TooFewMatches;
    return est;
  }

  StereoPointsSoA soa;
  soa.assign(points);
  const double threshold_sq = config.ransac.inlier_threshold_px * config.ransac.inlier_threshold_px;
  const RansacBest best = run_ransac(points, soa, camera, config.ransac, prior, threshold_sq, rng, &est.ransac, pool);
  if (!best.found) {
    est.status = EstimateStatus::SolverFailed;
    return est;
  }
  est.ransac.inliers = best.inliers;
  est.ransac.chosen_samples.push_back(best.sample);
  if (best.inliers < min_inliers) {
    est.status = EstimateStatus::TooFewInliers;
    return est;
  }

  SE3 T = best.T;
  std::vector<std::uint32_t> inliers;
  inliers.reserve(n);
  est.status =
      refine_on_inliers(points, soa, camera, config.pose_solver, threshold_sq, min_inliers, &T, &inliers, &est);
  if (est.status != EstimateStatus::Ok) return est;

  std::vector<StereoPoint> inlier_points;
  gather(points, inliers, &inlier_points);
  if (config.pose_solver.refinement == Refinement::Joint) {
    // Motion and points together on the final inliers (the inlier set stays as selected).
    const SolverResult joint =
        refine_joint(inlier_points, camera, T, config.pose_solver.max_iterations, config.pose_solver.convergence_step);
    est.gn_iterations += joint.iterations;
    if (!joint.ok() || !is_finite(joint.T_cur_prev)) {
      est.status = EstimateStatus::SolverFailed;
      return est;
    }
    T = joint.T_cur_prev;
  }
  const double cost = reprojection_cost(inlier_points, camera, T);
  est.rmse_px = std::sqrt(cost / (2.0 * static_cast<double>(inlier_points.size())));
  est.inlier_indices.reserve(inliers.size());
  for (const std::uint32_t i : inliers) est.inlier_indices.push_back(points[i].quad_index);
  est.T_cur_prev = T;
  est.status = EstimateStatus::Ok;
  return est;
}

}  // namespace esvo::estimation
