#pragma once
// Frame-to-frame stereo motion: 3-point RANSAC around Gauss-Newton on the stereo reprojection error,
// as in libviso2 / StereoScan (Geiger et al. 2011), in rectified coordinates.
//
//   1. Triangulate every quad from its previous stereo pair (stereo_reprojection.hpp); quads with a
//      non-finite coordinate or a disparity below triangulation.min_disparity_px are dropped. Fewer
//      than max(3, min_inliers) usable quads: TooFewMatches.
//   2. `ransac.iterations` hypotheses. Each draws 3 distinct usable quads with rng.uniform_index
//      (a duplicate is redrawn), runs Gauss-Newton from the prior on them (hypothesis_max_iterations,
//      hypothesis_convergence_step, no step halving: a step that increases the cost ends it) and, if the solver did not
//      fail, counts the inliers: quads with max(|r_left|, |r_right|) < inlier_threshold_px (both current views within
//      the threshold). The best hypothesis has the most inliers; ties keep the first one found. Counting stops early
//      once a hypothesis cannot beat the best one any more (deterministic; the result is unchanged).
//      With ransac.confidence > 0 the loop stops early once an all-inlier sample has been drawn with
//      that probability (standard RANSAC bound on the best inlier ratio; deterministic).
//      No valid hypothesis: SolverFailed.
//   3. Gauss-Newton from the best hypothesis on its inliers (pose_solver), inliers recomputed at the
//      refined pose, Gauss-Newton again on them, and the inliers recomputed once more at the final
//      pose: these are the reported inlier_indices, rmse_px is over them. Fewer than min_inliers at
//      any stage: TooFewInliers; a failed refinement: SolverFailed.
//   4. With pose_solver.refinement = joint: the motion and the inliers' 3D points are refined
//      together on all four observations of each quad (refine_joint, a two-view stereo bundle
//      adjustment); the inlier set stays that of step 3, rmse_px is taken at the final motion with the
//      previous-stereo points as in step 3.
//
// On failure T_cur_prev is the prior (finite; identity if the prior is not finite), so callers never
// see NaN poses; the status says what happened and the pipeline applies its failure policy.
// The rng is advanced only by the hypothesis draws, so the same (quads, config, rng state) always
// gives the same result.

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/estimation_config.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo {
class ThreadPool;
}  // namespace esvo

namespace esvo::estimation {

enum class EstimateStatus : std::uint8_t { Ok, TooFewMatches, TooFewInliers, SolverFailed };

// "ok", "too_few_matches", "too_few_inliers", "solver_failed".
[[nodiscard]] std::string_view status_name(EstimateStatus s) noexcept;

struct RansacReport {
  std::uint32_t hypotheses = 0;        // hypotheses drawn
  std::uint32_t valid_hypotheses = 0;  // hypotheses whose Gauss-Newton did not fail
  std::uint32_t inliers = 0;           // inliers of the best hypothesis (before refinement)
  // Quad indices (into the quads vector) of the best hypothesis' 3-point sample: one entry, or none
  // if no hypothesis was valid. A different seed visibly changes it.
  std::vector<std::array<std::uint32_t, 3>> chosen_samples;
};

struct MotionEstimate {
  EstimateStatus status = EstimateStatus::TooFewMatches;
  SE3 T_cur_prev;                             // p_cur = T_cur_prev * p_prev (rectified left frames)
  std::vector<std::uint32_t> inlier_indices;  // final inliers, ascending indices into the quads vector
  RansacReport ransac;
  double rmse_px = 0.0;             // sqrt(mean over inlier image points of |r|²): per-view pixel RMSE
  std::uint32_t gn_iterations = 0;  // Gauss-Newton iterations of the final refinements
  std::uint32_t usable_quads = 0;   // quads that survived triangulation
  [[nodiscard]] bool ok() const noexcept { return status == EstimateStatus::Ok; }
};

// `pool` (optional): the hypotheses are solved and scored on it; the result is the same without.
[[nodiscard]] MotionEstimate estimate_motion(const std::vector<QuadMatch>& quads, const RectifiedStereoCamera& camera,
                                             const EstimationConfig& config, Rng& rng, const SE3& prior_T_cur_prev,
                                             ThreadPool* pool = nullptr);

}  // namespace esvo::estimation
