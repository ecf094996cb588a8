#pragma once
// Trajectory evaluation: the metrics of rpg_trajectory_evaluation (ATE, relative error per
// sub-trajectory length, with its quirks), the paper's figure, TUM evaluate_rpe with a fixed 1 s
// delta, and path lengths. JSON-free: see report_json.hpp for the serialisation.
//
// Definitions (eval/README.md "Metric definitions"; frames and time in README "Conventions"):
//  * Frames. `estimate` holds T_world_cam; when `T_ref_cam` is given, each estimate pose becomes
//      T_world_ref = T_world_cam · T_ref_cam⁻¹
//    before anything else (T_ref_cam maps points of the camera frame into the reference body frame),
//    so that both trajectories describe the same body. Without it, identity is used.
//  * Reference interpolation (off by default): the reference is resampled at every estimate time
//    inside its time range (SE3 geodesic between the bracketing poses) before association.
//  * Association: rpg's (association.hpp), tolerance `max_diff_s`.
//  * Span: matched pairs whose reference time t satisfies start <= t <= end are evaluated (rpg's
//    start_end_time.yaml, applied to the reference time of matched pairs); the raw reference inside
//    [start, end] gives the trajectory length from which the sub-trajectory lengths are derived.
//    start/end come from `start_ns`/`end_ns`, else from the estimate's first/last timestamp when
//    `crop_to_estimate_span` (the default of `run`), else unbounded (rpg without the yaml).
//  * Alignment (alignment.hpp) over the first `align_frames` matched poses of the span.
//  * ATE per matched pose: trans = ‖p_ref - (s R p_est + t)‖ [m]; rot = ‖log(R R_est R_refᵀ)‖ [deg]
//    (rpg's logmap); scale = |‖s R p_est + t‖ / ‖p_ref‖ - 1| · 100 on the raw positions (rpg's
//    quirk: np.diff(p, 0) is p itself; a reference at the origin gives inf, 0/0 gives NaN).
//  * Relative error at length L (rpg): d = cumulative path length of the matched reference
//    positions; for every start i the end j = first index of the minimum of |d_j - (d_i + L)| over
//    j >= i, accepted if that minimum < 0.2 L; rpg then pairs the k-th accepted end with start index
//    k (it enumerates the list of accepted ends) — reproduced. Fewer than 2 accepted starts → empty.
//    E = ΔG⁻¹ ΔE with ΔE = E_i⁻¹E_j (translation × alignment scale, unaligned estimate) and
//    ΔG = G_i⁻¹G_j, conjugated by the rotation of E_j. trans = ‖t(E)‖, trans_perc = trans/L·100,
//    rot = arccos((tr R(E) - 1)/2) [deg], rot_deg_per_m = rot/L, yaw = |yaw| and gravity =
//    √(pitch² + roll²) of Euler 'rzyx' [deg].
//    Lengths: `relative_lengths_m` if given, else trunc(p · reference length, 2 decimals) for p in
//    `relative_percentages` (10..50 %).
//  * Paper figure: mean over the lengths with samples of trans_perc.rmse (t_pct) and of
//    rot_deg_per_m.rmse (r_deg_per_m); lengths_used says how many.
//  * RPE 1 s (TUM evaluate_rpe --fixed_delta --delta 1 --delta_unit s, all pairs, no subsampling):
//    over the estimate poses inside the span (unaligned; translation × alignment scale) and the whole
//    reference: for each estimate i, j = closest estimate time to t_i + 1 s (dropped if j is the
//    last); reference poses = closest reference times, rejected if farther than 2 × the median
//    reference interval; error = (E_j⁻¹E_i)⁻¹ (G_j⁻¹G_i). Reported RMSE translation [cm] and
//    rotation [deg] per delta → cm/s and °/s.
//  * Path lengths over the matched pairs of the span: Σ‖Δp‖ of the reference and of the (raw,
//    unscaled) estimate, and estimate/reference.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "esvo/eval/alignment.hpp"
#include "esvo/eval/association.hpp"
#include "esvo/eval/eval_config.hpp"
#include "esvo/eval/statistics.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/io/trajectory_io.hpp"

namespace esvo::eval {

struct EvalOptions {
  Alignment alignment = Alignment::Se3;
  int align_frames = -1;                 // -1: all matched poses of the span
  double max_diff_s = 0.02;              // association tolerance (rpg default)
  std::optional<std::int64_t> start_ns;  // absolute, inclusive, on reference time
  std::optional<std::int64_t> end_ns;    // absolute, inclusive, on reference time
  bool crop_to_estimate_span = true;     // used when start_ns/end_ns are not given
  std::optional<SE3> T_ref_cam;          // fixed extrinsic; identity when absent
  bool interpolate_reference = false;
  std::vector<double> relative_percentages = {0.1, 0.2, 0.3, 0.4, 0.5};
  std::vector<double> relative_lengths_m;  // overrides the percentages when non-empty
  double rpe_delta_s = 1.0;
};

// Options of `run`'s evaluation from its config section.
[[nodiscard]] EvalOptions options_from_config(const EvalConfig& config);

struct AbsoluteError {
  Stats trans;                                      // m
  Stats rot;                                        // deg
  Stats scale;                                      // %, rpg's quirk (see above)
  std::vector<double> trans_m, rot_deg, scale_pct;  // per matched pose of the span
};

struct RelativeError {
  double length_m = 0.0;
  Stats trans, trans_perc, rot, rot_deg_per_m, yaw, gravity;
  std::vector<double> start_distance_m;   // distance along the reference of each sample's start
  std::vector<double> trans_perc_values;  // per sample, for plots
  std::vector<double> rot_deg_per_m_values;
};

struct PaperFigure {
  double t_pct = 0.0;        // mean of trans_perc.rmse over the lengths with samples
  double r_deg_per_m = 0.0;  // mean of rot_deg_per_m.rmse over the lengths with samples
  int lengths_used = 0;
};

struct Rpe {
  double delta_s = 1.0;
  double trans_cm_per_s = 0.0;  // RMSE of the translation error per delta, in cm per second
  double rot_deg_per_s = 0.0;   // RMSE of the rotation error per delta, in degrees per second
  std::size_t num_pairs = 0;    // < 2: values are NaN (TUM's tool refuses)
};

struct PathLengths {
  double reference_m = 0.0;
  double estimate_m = 0.0;
  double ratio = 0.0;  // estimate / reference (NaN if the reference length is 0)
};

struct EvaluationResult {
  // What was evaluated.
  Alignment alignment = Alignment::Se3;
  int align_frames = -1;
  double max_diff_s = 0.02;
  bool ref_extrinsic_given = false;
  SE3 T_ref_cam;
  bool reference_interpolated = false;
  std::size_t estimate_poses = 0;                // in the estimate file
  std::size_t reference_poses = 0;               // in the reference (after interpolation, if any)
  std::optional<std::int64_t> start_ns, end_ns;  // the span bounds actually applied
  std::vector<IndexPair> matches;                // all associated pairs (rpg's stamped_est_gt_matches.txt)
  std::vector<IndexPair> evaluated;              // the matched pairs inside the span, in estimate order
  std::int64_t span_first_ns = 0;                // reference time of the first / last evaluated pair
  std::int64_t span_last_ns = 0;
  double reference_length_m = 0.0;  // raw reference path inside [start, end] (rpg's traj_length)

  AlignmentTransform transform;
  AbsoluteError ate;
  std::vector<RelativeError> relative;  // one per length, in the order of the lengths
  PaperFigure paper;
  Rpe rpe;
  PathLengths path_length;

  // The whole estimate in the reference body frame (T_ref_cam applied) and aligned:
  // T = [s R | t] ∘ T_world_ref with rotation R·R_i and position s R p_i + t. For plots.
  io::Trajectory aligned_estimate;
};

// Throws DataError if either trajectory is empty or no pose associates inside the span, ConfigError
// for impossible options (sim3 with 1 frame, non-positive max_diff or lengths).
[[nodiscard]] EvaluationResult evaluate(const io::Trajectory& estimate, const io::Trajectory& reference,
                                        const EvalOptions& options);

// --- building blocks (exposed for tests and benchmarks) ---

// Cumulative path length (rpg get_distance_from_start): d_0 = 0, d_k = d_{k-1} + ‖p_k - p_{k-1}‖.
[[nodiscard]] std::vector<double> distances_from_start(const std::vector<Vec3>& positions);

// rpg compute_comparison_indices_length in O(N log N): for each start i (in order) the end index,
// only for starts that have one (same list as rpg's, same tie-breaking).
[[nodiscard]] std::vector<std::size_t> comparison_indices_length(const std::vector<double>& distances, double length,
                                                                 double max_dist_diff);

// rpg's trans/rot log-map angle of a rotation matrix, in radians (transformations.logmap_so3 norm).
[[nodiscard]] double rpg_logmap_angle(const Mat3& R);

// Resamples `reference` at the estimate times inside its range (sorted copy; SE3 geodesic).
[[nodiscard]] io::Trajectory interpolate_at(const io::Trajectory& reference, const std::vector<std::int64_t>& t_ns);

}  // namespace esvo::eval
