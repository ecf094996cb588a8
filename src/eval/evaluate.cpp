#include "esvo/eval/evaluate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>

#include "esvo/common/error.hpp"

namespace esvo::eval {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
// transformations.py _EPS = numpy.finfo(float).eps * 4.0
constexpr double kTfEps = std::numeric_limits<double>::epsilon() * 4.0;

// rpg trajectory_utils.compute_angle: arccos(clip((tr R - 1)/2, -1, 1)) in degrees.
double compute_angle_deg(const Mat3& R) {
  const double c = (R.trace() - 1.0) / 2.0;
  return std::acos(std::min(1.0, std::max(-1.0, c))) * kRadToDeg;
}

struct YawPitchRoll {
  double yaw, pitch, roll;
};

// transformations.euler_from_matrix(M, 'rzyx') → (yaw, pitch, roll).
YawPitchRoll euler_rzyx(const Mat3& M) {
  const double cy = std::sqrt(M(0, 0) * M(0, 0) + M(1, 0) * M(1, 0));
  if (cy > kTfEps) {
    return {std::atan2(M(1, 0), M(0, 0)), std::atan2(-M(2, 0), cy), std::atan2(M(2, 1), M(2, 2))};
  }
  return {0.0, std::atan2(-M(2, 0), cy), std::atan2(-M(1, 2), M(1, 1))};
}

// TUM find_closest_index: binary search that keeps the closest element visited (strict <).
std::size_t find_closest_index(const std::vector<double>& L, double t) {
  std::size_t beginning = 0;
  double difference = std::abs(L[0] - t);
  std::size_t best = 0;
  std::size_t end = L.size();
  while (beginning < end) {
    const std::size_t middle = (end + beginning) / 2;
    if (std::abs(L[middle] - t) < difference) {
      difference = std::abs(L[middle] - t);
      best = middle;
    }
    if (t == L[middle]) return middle;
    if (L[middle] > t) {
      end = middle;
    } else {
      beginning = middle + 1;
    }
  }
  return best;
}

double median_of(std::vector<double> v) {
  if (v.empty()) return kNan;
  return compute_statistics(v).median;
}

struct TimedPoses {
  std::vector<double> t_s;
  std::vector<SE3> poses;
};

// A TUM-tool trajectory: a dict keyed by the float timestamp (a duplicate keeps the last pose),
// iterated in sorted key order.
TimedPoses tum_dict(const std::vector<std::int64_t>& t_ns, const std::vector<SE3>& poses,
                    const std::vector<std::size_t>& indices) {
  std::vector<std::pair<double, std::size_t>> keyed;
  keyed.reserve(indices.size());
  for (const std::size_t i : indices) keyed.emplace_back(ns_to_seconds_as_parsed(t_ns[i]), i);
  std::stable_sort(keyed.begin(), keyed.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  TimedPoses out;
  for (std::size_t k = 0; k < keyed.size(); ++k) {
    if (k + 1 < keyed.size() && keyed[k + 1].first == keyed[k].first) continue;  // last one wins
    out.t_s.push_back(keyed[k].first);
    out.poses.push_back(poses[keyed[k].second]);
  }
  return out;
}

Rpe compute_rpe(const TimedPoses& est, const TimedPoses& gt, double delta_s, double scale) {
  Rpe rpe;
  rpe.delta_s = delta_s;
  rpe.trans_cm_per_s = kNan;
  rpe.rot_deg_per_s = kNan;
  if (est.t_s.size() < 2 || gt.t_s.size() < 2) return rpe;
  std::vector<double> gt_intervals(gt.t_s.size() - 1);
  for (std::size_t k = 0; k + 1 < gt.t_s.size(); ++k) gt_intervals[k] = gt.t_s[k + 1] - gt.t_s[k];
  const double gt_max_time_difference = 2.0 * median_of(std::move(gt_intervals));

  double sum_t2 = 0.0;
  double sum_r2 = 0.0;
  std::size_t n = 0;
  const std::size_t last = est.t_s.size() - 1;
  for (std::size_t i = 0; i < est.t_s.size(); ++i) {
    const std::size_t j = find_closest_index(est.t_s, est.t_s[i] + delta_s);
    if (j == last) continue;
    const std::size_t g0 = find_closest_index(gt.t_s, est.t_s[i]);
    const std::size_t g1 = find_closest_index(gt.t_s, est.t_s[j]);
    if (std::abs(gt.t_s[g0] - est.t_s[i]) > gt_max_time_difference ||
        std::abs(gt.t_s[g1] - est.t_s[j]) > gt_max_time_difference) {
      continue;
    }
    const SE3 rel_gt = gt.poses[g1].inverse() * gt.poses[g0];
    SE3 rel_est = est.poses[j].inverse() * est.poses[i];
    rel_est.translation() *= scale;
    const SE3 err = rel_est.inverse() * rel_gt;
    const double t = err.translation().norm();
    const double r = compute_angle_deg(err.rotation_matrix()) / kRadToDeg;
    sum_t2 += t * t;
    sum_r2 += r * r;
    ++n;
  }
  rpe.num_pairs = n;
  if (n < 2) return rpe;
  const double nd = static_cast<double>(n);
  rpe.trans_cm_per_s = std::sqrt(sum_t2 / nd) * 100.0 / delta_s;
  rpe.rot_deg_per_s = std::sqrt(sum_r2 / nd) * kRadToDeg / delta_s;
  return rpe;
}

// rpg Trajectory.truncate(number, 2).
double truncate2(double x) { return std::trunc(x * 100.0) / 100.0; }

}  // namespace

EvalOptions options_from_config(const EvalConfig& config) {
  EvalOptions o;
  o.alignment = config.alignment;
  o.align_frames = config.align_frames;
  o.max_diff_s = config.max_diff_s;
  o.interpolate_reference = config.interpolate_reference;
  return o;
}

std::vector<double> distances_from_start(const std::vector<Vec3>& positions) {
  std::vector<double> d(positions.size(), 0.0);
  double acc = 0.0;
  for (std::size_t k = 1; k < positions.size(); ++k) {
    const Vec3 diff = positions[k] - positions[k - 1];
    acc += std::sqrt(diff.x() * diff.x() + diff.y() * diff.y() + diff.z() * diff.z());
    d[k] = acc;
  }
  return d;
}

std::vector<std::size_t> comparison_indices_length(const std::vector<double>& distances, double length,
                                                   double max_dist_diff) {
  // rpg: for each start i, scan j = i..N-1 keeping the first j with the smallest |d_j - (d_i + L)|
  // that is < max_dist_diff. d is non-decreasing, so the error is non-increasing left of the first
  // j1 with d_j >= target and non-decreasing from j1: the minimum is at j1 - 1 (its plateau's first
  // index) or at j1.
  std::vector<std::size_t> out;
  const std::size_t n = distances.size();
  out.reserve(n);
  const auto first = distances.begin();
  for (std::size_t i = 0; i < n; ++i) {
    const double target = distances[i] + length;
    const auto err = [&](std::size_t j) { return std::abs(distances[j] - target); };
    const auto from = first + static_cast<std::ptrdiff_t>(i);
    const std::size_t j1 = static_cast<std::size_t>(std::lower_bound(from, distances.end(), target) - first);
    const bool has_left = j1 > i;
    const bool has_right = j1 < n;
    std::size_t best = 0;
    double best_err = 0.0;
    if (has_left && (!has_right || err(j1 - 1) <= err(j1))) {
      best_err = err(j1 - 1);
      // first k in [i, j1-1] with err(k) <= best_err (err is non-increasing there)
      std::size_t lo = i;
      std::size_t hi = j1 - 1;
      while (lo < hi) {
        const std::size_t mid = lo + (hi - lo) / 2;
        if (err(mid) <= best_err) {
          hi = mid;
        } else {
          lo = mid + 1;
        }
      }
      best = lo;
    } else if (has_right) {
      best = j1;
      best_err = err(j1);
    } else {
      continue;
    }
    if (best_err < max_dist_diff) out.push_back(best);
  }
  return out;
}

double rpg_logmap_angle(const Mat3& R) {
  const double tr = R(0, 0) + R(1, 1) + R(2, 2);
  Vec3 omega;
  if (std::abs(tr + 1.0) < 1e-10) {
    if (std::abs(R(2, 2) + 1.0) > 1e-10) {
      omega = (std::numbers::pi / std::sqrt(2.0 + 2.0 * R(2, 2))) * Vec3(R(0, 2), R(1, 2), 1.0 + R(2, 2));
    } else if (std::abs(R(1, 1) + 1.0) > 1e-10) {
      omega = (std::numbers::pi / std::sqrt(2.0 + 2.0 * R(1, 1))) * Vec3(R(0, 1), 1.0 + R(1, 1), R(2, 1));
    } else {
      omega = (std::numbers::pi / std::sqrt(2.0 + 2.0 * R(0, 0))) * Vec3(1.0 + R(0, 0), R(1, 0), R(2, 0));
    }
  } else {
    double magnitude = 1.0;
    const double tr_3 = tr - 3.0;
    if (tr_3 < -1e-7) {
      const double theta = std::acos((tr - 1.0) / 2.0);
      magnitude = theta / (2.0 * std::sin(theta));
    } else {
      magnitude = 0.5 - tr_3 * tr_3 / 12.0;
    }
    omega = magnitude * Vec3(R(2, 1) - R(1, 2), R(0, 2) - R(2, 0), R(1, 0) - R(0, 1));
  }
  return std::sqrt(omega.x() * omega.x() + omega.y() * omega.y() + omega.z() * omega.z());
}

io::Trajectory interpolate_at(const io::Trajectory& reference, const std::vector<std::int64_t>& t_ns) {
  std::vector<std::size_t> order(reference.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return reference.t_ns[a] < reference.t_ns[b]; });
  std::vector<std::int64_t> times(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) times[k] = reference.t_ns[order[k]];
  io::Trajectory out;
  if (times.empty()) return out;
  for (const std::int64_t t : t_ns) {
    if (t < times.front() || t > times.back()) continue;
    const auto it = std::lower_bound(times.begin(), times.end(), t);
    const std::size_t k = static_cast<std::size_t>(it - times.begin());
    if (times[k] == t) {
      out.t_ns.push_back(t);
      out.poses.push_back(reference.poses[order[k]]);
      continue;
    }
    const std::int64_t t0 = times[k - 1];
    const std::int64_t t1 = times[k];
    const double s = static_cast<double>(t - t0) / static_cast<double>(t1 - t0);
    out.t_ns.push_back(t);
    out.poses.push_back(interpolate(reference.poses[order[k - 1]], reference.poses[order[k]], s));
  }
  return out;
}

namespace {

// Throws for inputs no evaluation can use and for impossible options.
void check_inputs(const io::Trajectory& estimate, const io::Trajectory& reference, const EvalOptions& options) {
  if (estimate.empty()) throw DataError("evaluation: the estimate has no poses");
  if (reference.empty()) throw DataError("evaluation: the reference has no poses");
  if (!(options.max_diff_s > 0.0)) {
    throw ConfigError("evaluation", {{"/max_diff_s", fmt::format("= {}: must be > 0", options.max_diff_s)}});
  }
  for (const double L : options.relative_lengths_m) {
    if (!(L > 0.0)) throw ConfigError("evaluation", {{"/relative_lengths_m", fmt::format("= {}: must be > 0", L)}});
  }
  if (!(options.rpe_delta_s > 0.0)) {
    throw ConfigError("evaluation", {{"/rpe_delta_s", fmt::format("= {}: must be > 0", options.rpe_delta_s)}});
  }
}

// The estimate in the reference body frame: T_world_ref = T_world_cam · T_ref_cam⁻¹.
io::Trajectory in_reference_body(const io::Trajectory& estimate, const std::optional<SE3>& T_ref_cam) {
  io::Trajectory out = estimate;
  if (T_ref_cam) {
    const SE3 T_cam_ref = T_ref_cam->inverse();
    for (auto& T : out.poses) T = T * T_cam_ref;
  }
  return out;
}

// The evaluated span [start, end] on reference time (unbounded where absent).
struct Span {
  std::optional<std::int64_t> start_ns, end_ns;
  [[nodiscard]] bool contains(std::int64_t t) const {
    return !((start_ns && t < *start_ns) || (end_ns && t > *end_ns));
  }
};

Span span_of(const EvalOptions& options, const io::Trajectory& estimate) {
  Span span{options.start_ns, options.end_ns};
  if (options.crop_to_estimate_span) {
    const auto [mn, mx] = std::minmax_element(estimate.t_ns.begin(), estimate.t_ns.end());
    if (!span.start_ns) span.start_ns = *mn;
    if (!span.end_ns) span.end_ns = *mx;
  }
  return span;
}

// Associates the poses and keeps the pairs inside the span (r.matches, r.evaluated, span bounds).
void associate_in_span(const io::Trajectory& estimate, const io::Trajectory& reference, const Span& span,
                       double max_diff_s, EvaluationResult* r) {
  r->matches = associate(estimate.t_ns, reference.t_ns, max_diff_s);
  for (const IndexPair& m : r->matches) {
    if (span.contains(reference.t_ns[m.reference])) r->evaluated.push_back(m);
  }
  if (r->evaluated.empty()) {
    throw DataError(fmt::format(
        "evaluation: no estimate pose associates with a reference pose within {} s{} ({} estimate poses, {} "
        "reference poses, {} associated before the span)",
        max_diff_s, (span.start_ns || span.end_ns) ? " inside the evaluated span" : "", estimate.size(),
        reference.size(), r->matches.size()));
  }
  r->span_first_ns = reference.t_ns[r->evaluated.front().reference];
  r->span_last_ns = reference.t_ns[r->evaluated.back().reference];
}

// Raw reference path inside the span (file order, as rpg's load_raw_groundtruth).
double reference_length_in_span(const io::Trajectory& reference, const Span& span) {
  std::vector<Vec3> raw;
  for (std::size_t k = 0; k < reference.size(); ++k) {
    if (span.contains(reference.t_ns[k])) raw.push_back(reference.poses[k].translation());
  }
  const auto d = distances_from_start(raw);
  return d.empty() ? 0.0 : d.back();
}

// The evaluated pairs' poses, positions and rotations (estimate and reference).
struct MatchedPoses {
  std::vector<SE3> T_es, T_gt;
  std::vector<Vec3> p_es, p_gt;
  std::vector<Mat3> R_es, R_gt;
};

MatchedPoses matched_poses(const io::Trajectory& estimate, const io::Trajectory& reference,
                           const std::vector<IndexPair>& pairs) {
  const std::size_t n = pairs.size();
  MatchedPoses m{std::vector<SE3>(n),  std::vector<SE3>(n),  std::vector<Vec3>(n),
                 std::vector<Vec3>(n), std::vector<Mat3>(n), std::vector<Mat3>(n)};
  for (std::size_t k = 0; k < n; ++k) {
    m.T_es[k] = estimate.poses[pairs[k].estimate];
    m.T_gt[k] = reference.poses[pairs[k].reference];
    m.p_es[k] = m.T_es[k].translation();
    m.p_gt[k] = m.T_gt[k].translation();
    m.R_es[k] = m.T_es[k].rotation_matrix();
    m.R_gt[k] = m.T_gt[k].rotation_matrix();
  }
  return m;
}

AbsoluteError absolute_error(const MatchedPoses& m, const AlignmentTransform& A) {
  const std::size_t n = m.p_es.size();
  AbsoluteError ate;
  ate.trans_m.resize(n);
  ate.rot_deg.resize(n);
  ate.scale_pct.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    const Vec3 p_al = A.apply(m.p_es[k]);
    ate.trans_m[k] = (m.p_gt[k] - p_al).norm();
    const Mat3 R_al = SO3::from_matrix(A.R_ref_est * m.R_es[k], 1e-3).matrix();
    ate.rot_deg[k] = rpg_logmap_angle(R_al * m.R_gt[k].transpose()) * kRadToDeg;
    ate.scale_pct[k] = std::abs((p_al.norm() / m.p_gt[k].norm() - 1.0) * 100.0);
  }
  ate.trans = compute_statistics(ate.trans_m);
  ate.rot = compute_statistics(ate.rot_deg);
  ate.scale = compute_statistics(ate.scale_pct);
  return ate;
}

// The sub-trajectory lengths: relative_lengths_m, else the percentages of the reference length.
std::vector<double> relative_lengths(const EvalOptions& options, double reference_length_m) {
  std::vector<double> lengths = options.relative_lengths_m;
  if (lengths.empty()) {
    for (const double pct : options.relative_percentages) lengths.push_back(truncate2(pct * reference_length_m));
  }
  return lengths;
}

// rpg's relative error at length L; `accum` = distances along the matched reference positions.
RelativeError relative_error(const MatchedPoses& m, const std::vector<double>& accum, double L, double scale) {
  RelativeError rel;
  rel.length_m = L;
  const std::vector<std::size_t> ends = comparison_indices_length(accum, L, 0.2 * L);
  std::vector<double> e_trans, e_rot, e_yaw, e_grav;
  if (ends.size() >= 2 && L > 0.0) {
    for (std::size_t idx = 0; idx < ends.size(); ++idx) {
      const std::size_t c = ends[idx];  // rpg pairs the idx-th accepted end with start idx
      SE3 dE = m.T_es[idx].inverse() * m.T_es[c];
      dE.translation() *= scale;
      const SE3 dG = m.T_gt[idx].inverse() * m.T_gt[c];
      const SE3 E = dG.inverse() * dE;
      const Mat3 R2 = m.R_es[c];
      const Mat3 R_w = R2 * E.rotation_matrix() * R2.transpose();
      const double tn = E.translation().norm();
      const YawPitchRoll ypr = euler_rzyx(R_w);
      const double rot = compute_angle_deg(R_w);
      e_trans.push_back(tn);
      rel.trans_perc_values.push_back(tn / L * 100.0);
      e_rot.push_back(rot);
      rel.rot_deg_per_m_values.push_back(rot / L);
      e_yaw.push_back(std::abs(ypr.yaw) * kRadToDeg);
      e_grav.push_back(std::sqrt(ypr.pitch * ypr.pitch + ypr.roll * ypr.roll) * kRadToDeg);
      rel.start_distance_m.push_back(accum[idx]);
    }
  }
  rel.trans = compute_statistics(e_trans);
  rel.trans_perc = compute_statistics(rel.trans_perc_values);
  rel.rot = compute_statistics(e_rot);
  rel.rot_deg_per_m = compute_statistics(rel.rot_deg_per_m_values);
  rel.yaw = compute_statistics(e_yaw);
  rel.gravity = compute_statistics(e_grav);
  return rel;
}

// The paper's figure: the mean RMSEs over the lengths that have samples.
PaperFigure paper_figure(const std::vector<RelativeError>& relative) {
  PaperFigure paper;
  double sum_t = 0.0;
  double sum_r = 0.0;
  for (const RelativeError& rel : relative) {
    if (rel.trans_perc.num_samples == 0) continue;
    sum_t += rel.trans_perc.rmse;
    sum_r += rel.rot_deg_per_m.rmse;
    ++paper.lengths_used;
  }
  if (paper.lengths_used > 0) {
    paper.t_pct = sum_t / paper.lengths_used;
    paper.r_deg_per_m = sum_r / paper.lengths_used;
  } else {
    paper.t_pct = kNan;
    paper.r_deg_per_m = kNan;
  }
  return paper;
}

// TUM RPE over the estimate poses inside the span and the whole reference.
Rpe rpe_in_span(const io::Trajectory& estimate, const io::Trajectory& reference, const Span& span, double delta_s,
                double scale) {
  std::vector<std::size_t> est_idx, ref_idx(reference.size());
  for (std::size_t k = 0; k < estimate.size(); ++k) {
    if (span.contains(estimate.t_ns[k])) est_idx.push_back(k);
  }
  std::iota(ref_idx.begin(), ref_idx.end(), std::size_t{0});
  return compute_rpe(tum_dict(estimate.t_ns, estimate.poses, est_idx),
                     tum_dict(reference.t_ns, reference.poses, ref_idx), delta_s, scale);
}

// Path lengths over the evaluated pairs; `accum` = distances along the matched reference positions.
PathLengths path_lengths(const std::vector<double>& accum, const std::vector<Vec3>& p_es) {
  PathLengths path;
  path.reference_m = accum.back();
  path.estimate_m = distances_from_start(p_es).back();
  path.ratio = path.reference_m > 0.0 ? path.estimate_m / path.reference_m : kNan;
  return path;
}

// The whole estimate aligned onto the reference, for plots.
io::Trajectory aligned(const io::Trajectory& estimate, const AlignmentTransform& A) {
  io::Trajectory out;
  out.t_ns = estimate.t_ns;
  out.poses.reserve(estimate.size());
  for (const SE3& T : estimate.poses) {
    out.poses.emplace_back(SO3::from_matrix(A.R_ref_est * T.rotation_matrix(), 1e-3), A.apply(T.translation()));
  }
  return out;
}

}  // namespace

EvaluationResult evaluate(const io::Trajectory& estimate_in, const io::Trajectory& reference_in,
                          const EvalOptions& options) {
  check_inputs(estimate_in, reference_in, options);
  EvaluationResult r;
  r.alignment = options.alignment;
  r.align_frames = options.align_frames;
  r.max_diff_s = options.max_diff_s;
  r.ref_extrinsic_given = options.T_ref_cam.has_value();
  r.T_ref_cam = options.T_ref_cam.value_or(SE3());
  r.reference_interpolated = options.interpolate_reference;
  r.estimate_poses = estimate_in.size();

  const io::Trajectory estimate = in_reference_body(estimate_in, options.T_ref_cam);
  const io::Trajectory reference =
      options.interpolate_reference ? interpolate_at(reference_in, estimate.t_ns) : reference_in;
  r.reference_poses = reference.size();
  const Span span = span_of(options, estimate);
  r.start_ns = span.start_ns;
  r.end_ns = span.end_ns;
  associate_in_span(estimate, reference, span, options.max_diff_s, &r);
  r.reference_length_m = reference_length_in_span(reference_in, span);

  const MatchedPoses m = matched_poses(estimate, reference, r.evaluated);
  r.transform = align_trajectory(m.p_es, m.p_gt, m.R_es, m.R_gt, options.alignment, options.align_frames);
  r.ate = absolute_error(m, r.transform);
  const std::vector<double> accum = distances_from_start(m.p_gt);
  for (const double L : relative_lengths(options, r.reference_length_m)) {
    r.relative.push_back(relative_error(m, accum, L, r.transform.scale));
  }
  r.paper = paper_figure(r.relative);
  r.rpe = rpe_in_span(estimate, reference, span, options.rpe_delta_s, r.transform.scale);
  r.path_length = path_lengths(accum, m.p_es);
  r.aligned_estimate = aligned(estimate, r.transform);
  return r;
}

}  // namespace esvo::eval
