#pragma once
// Configuration of the pose estimation: 3-point RANSAC around Gauss-Newton on stereo reprojection.

#include "esvo/config/visit.hpp"

namespace esvo::estimation {

struct RansacConfig {
  int iterations = 200;               // hypotheses per estimate (paper: 50; libviso2: 200)
  double inlier_threshold_px = 2.0;   // reprojection error for inliers (libviso2: 2 px)
  int min_inliers = 6;                // fewer: the estimate fails
  bool operator==(const RansacConfig&) const = default;
};

struct PoseSolverConfig {
  int max_iterations = 20;
  double convergence_step = 1e-10;    // stop when |δ| falls below this
  bool operator==(const PoseSolverConfig&) const = default;
};

struct EstimationConfig {
  RansacConfig ransac;
  PoseSolverConfig pose_solver;
  bool operator==(const EstimationConfig&) const = default;
};

template <class V>
void visit_fields(V& v, RansacConfig& c) {
  v.field("iterations", c.iterations, "RANSAC hypotheses per estimate", config::in_range(1, 100000));
  v.field("inlier_threshold_px", c.inlier_threshold_px, "inlier reprojection threshold [px]", config::greater_than(0.0));
  v.field("min_inliers", c.min_inliers, "minimum inliers for a valid estimate", config::at_least(3));
}
template <class V>
void visit_fields(V& v, PoseSolverConfig& c) {
  v.field("max_iterations", c.max_iterations, "Gauss-Newton iterations", config::in_range(1, 1000));
  v.field("convergence_step", c.convergence_step, "stop when the update norm is below this", config::greater_than(0.0));
}
template <class V>
void visit_fields(V& v, EstimationConfig& c) {
  v.object("ransac", c.ransac, "3-point RANSAC");
  v.object("pose_solver", c.pose_solver, "Gauss-Newton refinement");
}

}  // namespace esvo::estimation
