#pragma once
// Configuration of the pose estimation: 3-point RANSAC around Gauss-Newton on stereo reprojection.

#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::estimation {

struct TriangulationConfig {
  // Quads whose previous disparity u_L - u_R is below this are not used (points at or beyond
  // z = f b / min_disparity_px: too far to constrain anything, or behind the rig for d <= 0).
  double min_disparity_px = 0.5;
  bool operator==(const TriangulationConfig&) const = default;
};

struct RansacConfig {
  int iterations = 200;                       // hypotheses per estimate (paper: 50; libviso2: 200)
  double inlier_threshold_px = 2.0;           // max(|r_left|, |r_right|) below this: inlier (libviso2: 2 px)
  int min_inliers = 6;                        // fewer: the estimate fails
  int hypothesis_max_iterations = 10;         // Gauss-Newton iterations of one 3-point hypothesis
  double hypothesis_convergence_step = 1e-6;  // |δ| at which a hypothesis has converged (libviso2: 1e-6)
  // Adaptive stop (deterministic: depends only on the data and the draws): after k hypotheses, stop
  // once 1 - (1 - w³)^k >= confidence, w = best inlier count / usable quads, i.e. an all-inlier sample
  // has been drawn with that probability. 0 disables it: always `iterations` hypotheses (libviso2).
  double confidence = 0.0;
  bool operator==(const RansacConfig&) const = default;
};

// What the final refinement on the inliers optimises.
//   motion: the motion only; the 3D points stay where the previous stereo pair put them (libviso2).
//   joint:  the motion and every inlier's 3D point together, on all four observations of its quad
//           (a two-view stereo bundle adjustment). The previous disparities are noisy too: holding
//           them fixed is an errors-in-variables fit that shrinks the translation, most of all the
//           sideways one that a rotation can imitate when depths vary little (simulated MVSEC
//           flights: 7-13 % short; joint brings the mean t % from 8.8 to 5.5). The default.
enum class Refinement { Motion, Joint };
inline constexpr config::EnumNames<Refinement, 2> kRefinementNames{
    {{"motion", Refinement::Motion}, {"joint", Refinement::Joint}}};

struct PoseSolverConfig {
  int max_iterations = 20;         // Gauss-Newton iterations of each refinement on the inliers
  double convergence_step = 1e-8;  // stop when |δ| falls below this (libviso2: 1e-8)
  Refinement refinement = Refinement::Joint;
  bool operator==(const PoseSolverConfig&) const = default;
};

struct EstimationConfig {
  TriangulationConfig triangulation;
  RansacConfig ransac;
  PoseSolverConfig pose_solver;
  bool operator==(const EstimationConfig&) const = default;
  // No rule spans two fields here: each field's range is its constraint in visit_fields.
  [[nodiscard]] std::vector<ConfigIssue> check() const { return {}; }
};

template <class V>
void visit_fields(V& v, TriangulationConfig& c) {
  v.field("min_disparity_px", c.min_disparity_px, "minimum previous disparity of a usable quad [px]",
          config::greater_than(0.0));
}
template <class V>
void visit_fields(V& v, RansacConfig& c) {
  v.field("iterations", c.iterations, "RANSAC hypotheses per estimate", config::in_range(1, 100000));
  v.field("inlier_threshold_px", c.inlier_threshold_px, "inlier threshold on max(left, right) reprojection error [px]",
          config::greater_than(0.0));
  v.field("min_inliers", c.min_inliers, "minimum inliers for a valid estimate", config::at_least(3));
  v.field("hypothesis_max_iterations", c.hypothesis_max_iterations, "Gauss-Newton iterations per hypothesis",
          config::in_range(1, 1000));
  v.field("hypothesis_convergence_step", c.hypothesis_convergence_step,
          "a hypothesis has converged when the update norm is below this", config::greater_than(0.0));
  v.field("confidence", c.confidence,
          "stop early once an all-inlier sample was drawn with this probability (0: never, libviso2)",
          config::in_range(0.0, 0.999999));
}
template <class V>
void visit_fields(V& v, PoseSolverConfig& c) {
  v.field("max_iterations", c.max_iterations, "Gauss-Newton iterations per refinement", config::in_range(1, 1000));
  v.field("convergence_step", c.convergence_step, "stop when the update norm is below this", config::greater_than(0.0));
  v.enumeration("refinement", c.refinement, kRefinementNames,
                "final refinement on the inliers: motion (points fixed) or joint (motion and points, all four views)");
}
template <class V>
void visit_fields(V& v, EstimationConfig& c) {
  v.object("triangulation", c.triangulation, "3D points from the previous stereo pair");
  v.object("ransac", c.ransac, "3-point RANSAC");
  v.object("pose_solver", c.pose_solver, "Gauss-Newton refinement");
}

}  // namespace esvo::estimation
