// Diagnostic, NOT a timing benchmark: per-quad errors of the stereo frontend and per-frame errors of
// the motion estimator against the simulator's own ground truth, on a sequence written by
// `esvo-cli simulate`. It lives in tests/bench only because that glob builds standalone programs
// linked with the library; it has its own main and measures no time.
//
// Usage:
//   vo_ground_truth_errors_bench --config configs/mvsec_indoor_flying.json --input data/sim_if
//       [--prior oracle|identity] [--events-per-estimate N] [--set /json/pointer=value ...]
//       [--steps] [--json summary.json]
//
//   --config F               run config (JSON); --set overrides go through config::load_run_config
//   --input SEQ              directory written by `esvo-cli simulate` (must contain sim.json)
//   --prior oracle|identity  motion prediction given to the frontend's temporal matching: the ground
//                            truth T_cur_prev (default, isolates matching errors) or identity
//   --events-per-estimate N  left events per frame (default: /pipeline/trigger/events_per_estimate)
//   --steps                  one line per frame: GT and estimated translation [cm] and rotation vector
//                            [deg], inliers/quads, rmse
//   --json FILE              every summary number, written atomically (null where undefined)
// Exit codes as esvo-cli: 0 ok, 1 internal, 2 usage/config, 3 input/data.
//
// Method. The events are replayed through frontend::StereoFrontend with a plain event-count trigger
// (a frame every N left events at t = t(N-th event) + 1 µs, every event with t < frame time fed
// before the frame; no max-interval trigger, no keyframes: every frame is matched against the
// previous one). The ground truth comes from re-creating the simulator from sim.json (options, seed,
// time origin):
//   T_world_rect(t) = trajectory.pose(t - origin) · T_rect_rawᵀ,  T_rect_raw = R_rect_left;
//   the 3-D point of a quad = scene().cast of the rectified left ray of prev_left at the previous
//   frame time (in the previous rectified left frame), projected with the GT T_cur_prev into the
//   current left/right views; its GT disparity is f·b/z.
// Per frame, estimation::estimate_motion (identity prior, Rng::derive(random_seed, "ransac",
// frame_index), frame_index 0 being the first frame, as in the pipeline) is compared with the GT
// motion; both poses are also scored on the quads (inliers with max(|r_l|, |r_r|) < 2 px and their
// mean squared error |r_l|² + |r_r|²).
//
// Reported: the per-frame estimate errors (|t| GT vs estimated, translation and rotation error),
// inliers and mean squared error at GT vs at the estimate, the measured-vs-GT flow (means, slope of
// the least-squares fit measured = a · GT over all quads and over |e| < 1 px, per GT-flow bin), the
// two-variable fit measured = a · GT_cur + b · GT_prev_interval (does matching lag one interval?),
// the stuck fraction (GT flow > 0.5 px, measured < 0.25 px), the along/across-flow split of the
// current-left error, percentiles of |cur_left err|, |cur_right err|, |disparity err|, and the signed
// disparity error (median, robust mean over |e| < 1 px, absolute and relative, a histogram in 1 px
// bins), and the bad-disparity rate (|e| > 1 px) at GT depth discontinuities (the depth in a 7x7 px
// patch around prev_left spans more than 15 %) vs elsewhere. A statistic without data prints "n/a"
// (JSON null).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "cli/commands.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/estimation/motion_estimator.hpp"
#include "esvo/frontend/stereo_frontend.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/json_visitors.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/sim/options.hpp"
#include "esvo/sim/simulator.hpp"

namespace {

using namespace esvo;
namespace fs = std::filesystem;
using Json = nlohmann::ordered_json;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
constexpr double kCmPerM = 100.0;
constexpr double kScoreInlierPx = 2.0;        // pose scoring: max(|r_l|, |r_r|) below this is an inlier
constexpr double kScoreMinDisparityPx = 0.5;  // pose scoring: quads with a smaller disparity are skipped
constexpr double kRobustErrorPx = 1.0;        // |cur_left err| (or |disparity err|) below this: well matched
constexpr double kAlongFlowMinPx = 0.3;       // along/across-flow split only where the GT flow has a direction
constexpr double kMovingFlowPx = 0.5;         // stuck: GT flow above this ...
constexpr double kStuckFlowPx = 0.25;         // ... but measured flow below this
constexpr double kBadErrorPx = 2.0;           // |cur_left err| above this counts as a gross error
constexpr int kFlowBins = 5;                  // GT flow bins [0,1), [1,2), [2,3), [3,4), [4,inf) px
constexpr int kPatchRadiusPx = 3;             // depth discontinuity: GT depth sampled at offsets {-r, 0, r}² ...
constexpr double kDepthJumpRatio = 1.15;      // ... max depth > this · min depth (or a ray into nothing)
constexpr double kBadDisparityPx = 1.0;       // |disparity err| above this: a bad disparity
constexpr int kHistogramMinPx = -6;           // signed disparity error histogram: unit bins [-6, 6) px,
constexpr int kHistogramBins = 12;            // the end bins also take everything beyond

using Stat = std::optional<double>;  // nullopt: undefined (no data, zero denominator)

Stat ratio(double num, double den) {
  if (den == 0.0 || !std::isfinite(num) || !std::isfinite(den)) return std::nullopt;
  return num / den;
}
Stat scaled(Stat s, double k) { return s ? Stat(*s * k) : std::nullopt; }
Stat root(Stat s) { return s && *s >= 0.0 ? Stat(std::sqrt(*s)) : std::nullopt; }

// ------------------------------------------------------------------------------------------------
// Small accumulators.

struct Mean {
  double sum = 0.0;
  double sum_sq = 0.0;
  std::uint64_t n = 0;
  void add(double x) {
    sum += x;
    sum_sq += x * x;
    ++n;
  }
  [[nodiscard]] Stat mean() const { return ratio(sum, static_cast<double>(n)); }
  [[nodiscard]] Stat rms() const { return root(ratio(sum_sq, static_cast<double>(n))); }
};

// Least squares y = a·x over 2-D samples (through the origin): a = Σ y·x / Σ x·x.
struct SlopeFit {
  double sxy = 0.0;
  double sxx = 0.0;
  std::uint64_t n = 0;
  void add(const Vec2& y, const Vec2& x) {
    sxy += y.dot(x);
    sxx += x.dot(x);
    ++n;
  }
  [[nodiscard]] Stat slope() const { return ratio(sxy, sxx); }
};

// Least squares y = a·x1 + b·x2 over 2-D samples, by the normal equations.
struct TwoSlopeFit {
  double a11 = 0.0, a12 = 0.0, a22 = 0.0, b1 = 0.0, b2 = 0.0;
  std::uint64_t n = 0;
  void add(const Vec2& y, const Vec2& x1, const Vec2& x2) {
    a11 += x1.dot(x1);
    a12 += x1.dot(x2);
    a22 += x2.dot(x2);
    b1 += y.dot(x1);
    b2 += y.dot(x2);
    ++n;
  }
  [[nodiscard]] std::pair<Stat, Stat> slopes() const {
    const double det = a11 * a22 - a12 * a12;
    return {ratio(b1 * a22 - b2 * a12, det), ratio(a11 * b2 - a12 * b1, det)};
  }
};

// All samples, for order statistics. quantile(p) = sorted[floor(p·(n-1))]; median = sorted[n/2].
struct Samples {
  std::vector<double> values;
  bool sorted = false;
  void add(double x) {
    values.push_back(x);
    sorted = false;
  }
  void sort() {
    if (!sorted) std::sort(values.begin(), values.end());
    sorted = true;
  }
  [[nodiscard]] Stat quantile(double p) {
    if (values.empty()) return std::nullopt;
    sort();
    return values[static_cast<std::size_t>(p * static_cast<double>(values.size() - 1))];
  }
  [[nodiscard]] Stat median() {
    if (values.empty()) return std::nullopt;
    sort();
    return values[values.size() / 2];
  }
  [[nodiscard]] Stat fraction_above(double threshold) const {
    const auto n = std::count_if(values.begin(), values.end(), [threshold](double x) { return x > threshold; });
    return ratio(static_cast<double>(n), static_cast<double>(values.size()));
  }
};

// ------------------------------------------------------------------------------------------------
// Ground truth from the simulator itself.

class SimGroundTruth {
 public:
  // Reads DIR/sim.json (IoError if missing/unreadable, DataError if it lacks options/seed/origin).
  SimGroundTruth(const fs::path& dir, const SO3& R_rect_left)
      : SimGroundTruth(read_sim_json(dir / "sim.json"), (dir / "sim.json").string(), R_rect_left) {}

  [[nodiscard]] SE3 T_world_rect(std::int64_t t_us) const {
    return simulator_.trajectory().pose(t_us - origin_us_) * T_rect_raw_.inverse();
  }
  // The scene point seen along the rectified left ray of `px` from the camera at T_world_rect, in
  // that rectified left frame; nullopt if the ray hits nothing.
  [[nodiscard]] std::optional<Vec3> point_on_ray(const RectifiedStereoCamera& cam, const SE3& T_world_rect,
                                                 const Vec2& px) const {
    const Vec3 ray = Vec3((px.x() - cam.cx) / cam.f, (px.y() - cam.cy) / cam.f, 1.0).normalized();
    double intensity = 0.0;
    const double lambda =
        simulator_.scene().cast(T_world_rect.translation(), T_world_rect.rotation_matrix() * ray, 0.0, &intensity);
    if (!std::isfinite(lambda)) return std::nullopt;
    return ray * lambda;
  }
  // Whether the GT depth around `px` jumps: the rays at offsets {-r, 0, r}² px (r = kPatchRadiusPx)
  // span more than kDepthJumpRatio in depth, or one of them hits nothing.
  [[nodiscard]] bool near_depth_discontinuity(const RectifiedStereoCamera& cam, const SE3& T_world_rect,
                                              const Vec2& px) const {
    double z_min = std::numeric_limits<double>::infinity();
    double z_max = 0.0;
    for (int dy = -kPatchRadiusPx; dy <= kPatchRadiusPx; dy += kPatchRadiusPx) {
      for (int dx = -kPatchRadiusPx; dx <= kPatchRadiusPx; dx += kPatchRadiusPx) {
        const std::optional<Vec3> X = point_on_ray(cam, T_world_rect, px + Vec2(dx, dy));
        if (!X) return true;
        z_min = std::min(z_min, X->z());
        z_max = std::max(z_max, X->z());
      }
    }
    return z_max > kDepthJumpRatio * z_min;
  }

 private:
  static nlohmann::json read_sim_json(const fs::path& path) {
    if (!fs::is_regular_file(path)) {
      throw IoError(path.string() + ": not found; --input must be a directory written by `esvo-cli simulate`");
    }
    try {
      return nlohmann::json::parse(io::read_file(path));
    } catch (const nlohmann::json::exception& e) {
      throw IoError(path.string() + ": invalid JSON: " + e.what());
    }
  }
  SimGroundTruth(const nlohmann::json& j, const std::string& source, const SO3& R_rect_left)
      : simulator_(parse_options(j, source), field<std::uint64_t>(j, "/seed", source)),
        origin_us_(field<std::int64_t>(j, "/time/origin_us", source)),
        T_rect_raw_(R_rect_left, Vec3::Zero()) {}
  template <class T>
  static T field(const nlohmann::json& j, const char* pointer, const std::string& source) {
    const nlohmann::json::json_pointer p(pointer);
    if (!j.contains(p) || !j.at(p).is_number_integer()) {
      throw DataError(source + ": " + pointer + ": expected an integer");
    }
    return j.at(p).get<T>();
  }
  static sim::SimOptions parse_options(const nlohmann::json& j, const std::string& source) {
    if (!j.contains("options") || !j["options"].is_object()) throw DataError(source + ": /options: expected an object");
    return config::parse_struct<sim::SimOptions>(j["options"], source);
  }

  sim::Simulator simulator_;
  std::int64_t origin_us_;
  SE3 T_rect_raw_;
};

// GT of one quad: its 3-D point in the previous rectified left frame and where it should be seen.
struct QuadTruth {
  Vec3 X_prev;
  double disparity_px;  // GT disparity at the previous frame
  Vec2 cur_left, cur_right;
  Vec2 flow;                               // GT left flow of this interval (from prev_left, which lies on the GT ray)
  std::optional<Vec2> flow_prev_interval;  // GT left flow of the interval before (from the frame before)
  bool depth_discontinuity = false;        // near_depth_discontinuity at prev_left
};

// ------------------------------------------------------------------------------------------------
// Statistics.

struct EstimateErrors {
  std::uint64_t frames = 0;  // estimates attempted
  std::uint64_t ok = 0;
  Mean t_gt_m, t_est_m, t_err_m, rot_err_deg;
  Mean inliers_gt, inliers_est;
  Mean mse_gt_px2, mse_est_px2;  // per frame: mean |r_l|² + |r_r|² over that pose's inliers
};

struct PoseScore {
  int inliers = 0;
  double sum_sq_px2 = 0.0;
  [[nodiscard]] double mean_sq_px2() const { return sum_sq_px2 / std::max(inliers, 1); }
};

// The quads scored at a pose T_cur_prev (triangulated from their previous stereo pair).
PoseScore score_pose(const std::vector<QuadMatch>& quads, const RectifiedStereoCamera& cam, const SE3& T_cur_prev) {
  PoseScore s;
  for (const QuadMatch& q : quads) {
    const double d = q.prev_left.x() - q.prev_right.x();
    if (d < kScoreMinDisparityPx) continue;
    const Vec3 X = T_cur_prev * cam.triangulate(q.prev_left, d);
    if (X.z() <= 0) continue;
    const double el = (cam.project_left(X) - q.cur_left).norm();
    const double er = (cam.project_right(X) - q.cur_right).norm();
    if (std::max(el, er) < kScoreInlierPx) {
      ++s.inliers;
      s.sum_sq_px2 += el * el + er * er;
    }
  }
  return s;
}

struct FlowStats {
  Mean measured_px, gt_px;
  SlopeFit all, robust;                        // measured = a · GT flow; robust: |cur_left err| < 1 px
  std::array<SlopeFit, kFlowBins> by_gt_flow;  // robust quads by |GT flow|
  TwoSlopeFit two_interval;  // robust quads: measured = a · GT flow + b · GT flow of the interval before
  std::uint64_t moving = 0, stuck = 0;
};

// How often a disparity is bad (|err| > kBadDisparityPx) in one class of quads.
struct BadRate {
  std::uint64_t quads = 0;
  std::uint64_t bad = 0;
  void add(bool is_bad) {
    ++quads;
    bad += is_bad ? 1 : 0;
  }
  [[nodiscard]] Stat rate() const { return ratio(static_cast<double>(bad), static_cast<double>(quads)); }
};

// Counts of the signed disparity error in unit bins [kHistogramMinPx + k, kHistogramMinPx + k + 1).
std::array<std::uint64_t, kHistogramBins> signed_histogram(const std::vector<double>& errors_px) {
  std::array<std::uint64_t, kHistogramBins> h{};
  for (const double e : errors_px) {
    const int b = std::clamp(static_cast<int>(std::floor(e)) - kHistogramMinPx, 0, kHistogramBins - 1);
    ++h[static_cast<std::size_t>(b)];
  }
  return h;
}

struct QuadErrors {
  std::uint64_t quads = 0;
  std::uint64_t without_truth = 0;                        // the GT ray hit nothing
  Mean along_flow_px, across_flow_px, gt_flow_moving_px;  // quads with GT flow > 0.3 px
  Mean cur_right_px;                                      // |cur_right err| (rms)
  Mean disparity_px;                                      // signed disparity error (mean, rms)
  Mean disparity_robust_px, disparity_robust_rel;         // signed, |e| < 1 px
  BadRate disparity_at_discontinuity, disparity_elsewhere;
  Samples cur_left_abs, cur_right_abs, disparity_abs, disparity_signed;
};

struct Summary {
  std::uint64_t frames = 0;  // evaluated frames (all but the first)
  EstimateErrors estimate;
  FlowStats flow;
  QuadErrors quad;
};

void add_quad(const QuadMatch& q, const QuadTruth& gt, QuadErrors* qe, FlowStats* fs) {
  const double disp = q.prev_left.x() - q.prev_right.x();
  const double disp_err = disp - gt.disparity_px;
  qe->disparity_px.add(disp_err);
  qe->disparity_abs.add(std::abs(disp_err));
  qe->disparity_signed.add(disp_err);
  if (std::abs(disp_err) < kRobustErrorPx) {
    qe->disparity_robust_px.add(disp_err);
    qe->disparity_robust_rel.add(disp_err / gt.disparity_px);
  }
  (gt.depth_discontinuity ? qe->disparity_at_discontinuity : qe->disparity_elsewhere)
      .add(std::abs(disp_err) > kBadDisparityPx);

  const Vec2 e = q.cur_left - gt.cur_left;
  const Vec2 measured = q.cur_left - q.prev_left;
  const bool robust = e.norm() < kRobustErrorPx;
  const double gt_flow_px = gt.flow.norm();
  if (robust && gt.flow_prev_interval) fs->two_interval.add(measured, gt.flow, *gt.flow_prev_interval);
  fs->all.add(measured, gt.flow);
  if (robust) {
    fs->robust.add(measured, gt.flow);
    fs->by_gt_flow[static_cast<std::size_t>(std::min(kFlowBins - 1, static_cast<int>(gt_flow_px)))].add(measured,
                                                                                                        gt.flow);
  }
  fs->measured_px.add(measured.norm());
  fs->gt_px.add(gt_flow_px);
  if (gt_flow_px > kMovingFlowPx) {
    ++fs->moving;
    if (measured.norm() < kStuckFlowPx) ++fs->stuck;
  }

  if (gt_flow_px > kAlongFlowMinPx) {
    qe->along_flow_px.add(e.dot(gt.flow) / gt_flow_px);
    qe->across_flow_px.add(std::abs(e.x() * gt.flow.y() - e.y() * gt.flow.x()) / gt_flow_px);
    qe->gt_flow_moving_px.add(gt_flow_px);
  }
  qe->cur_right_px.add((q.cur_right - gt.cur_right).norm());
  qe->cur_right_abs.add((q.cur_right - gt.cur_right).norm());
  qe->cur_left_abs.add(e.norm());
}

// ------------------------------------------------------------------------------------------------
// Output.

std::string fmt(Stat s, int precision = 3) {
  if (!s || !std::isfinite(*s)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", precision, *s);
  return buf;
}
std::string pct(Stat fraction, int precision = 1) { return fmt(scaled(fraction, 100.0), precision) + "%"; }
Json js(Stat s) { return s && std::isfinite(*s) ? Json(*s) : Json(nullptr); }

Json percentiles_json(Samples& s) {
  return {{"n", s.values.size()},        {"p25", js(s.quantile(0.25))}, {"p50", js(s.quantile(0.5))},
          {"p75", js(s.quantile(0.75))}, {"p90", js(s.quantile(0.9))},  {"above_1px", js(s.fraction_above(1.0))}};
}
void print_percentiles(const char* name, Samples& s) {
  std::printf("%-10s |e| p25 %s p50 %s p75 %s p90 %s  >1px %s\n", name, fmt(s.quantile(0.25)).c_str(),
              fmt(s.quantile(0.5)).c_str(), fmt(s.quantile(0.75)).c_str(), fmt(s.quantile(0.9)).c_str(),
              pct(s.fraction_above(1.0)).c_str());
}
std::string bin_name(int b) {
  return "[" + std::to_string(b) + "," + (b + 1 < kFlowBins ? std::to_string(b + 1) : std::string("inf")) + ")";
}

void print_summary(Summary& s) {
  QuadErrors& q = s.quad;
  FlowStats& f = s.flow;
  const EstimateErrors& e = s.estimate;
  const auto with_truth = static_cast<double>(q.quads - q.without_truth);
  std::printf("frames %llu quads/frame %s (without GT point: %llu)  mean gt flow (>%.1f px) %s px\n",
              static_cast<unsigned long long>(s.frames),
              fmt(ratio(static_cast<double>(q.quads), static_cast<double>(s.frames)), 1).c_str(),
              static_cast<unsigned long long>(q.without_truth), kAlongFlowMinPx,
              fmt(q.gt_flow_moving_px.mean(), 2).c_str());
  std::printf("cur_left err: along-flow mean %s rms %s | perp rms %s | median |e| %s p90 %s  >2px %s\n",
              fmt(q.along_flow_px.mean()).c_str(), fmt(q.along_flow_px.rms()).c_str(),
              fmt(q.across_flow_px.rms()).c_str(), fmt(q.cur_left_abs.quantile(0.5)).c_str(),
              fmt(q.cur_left_abs.quantile(0.9)).c_str(),
              pct(ratio(static_cast<double>(std::count_if(q.cur_left_abs.values.begin(), q.cur_left_abs.values.end(),
                                                          [](double x) { return x > kBadErrorPx; })),
                        with_truth))
                  .c_str());
  std::printf("cur_right err rms %s | prev disparity err mean %s rms %s\n", fmt(q.cur_right_px.rms()).c_str(),
              fmt(q.disparity_px.mean()).c_str(), fmt(q.disparity_px.rms()).c_str());
  std::printf("stuck (gt flow>%.1f, measured<%.2f): %s of %llu\n", kMovingFlowPx, kStuckFlowPx,
              pct(ratio(static_cast<double>(f.stuck), static_cast<double>(f.moving))).c_str(),
              static_cast<unsigned long long>(f.moving));
  std::printf("estimates ok %llu of %llu: mean |t| gt %s cm est %s cm err %s cm | rot err %s deg\n",
              static_cast<unsigned long long>(e.ok), static_cast<unsigned long long>(e.frames),
              fmt(scaled(e.t_gt_m.mean(), kCmPerM), 2).c_str(), fmt(scaled(e.t_est_m.mean(), kCmPerM), 2).c_str(),
              fmt(scaled(e.t_err_m.mean(), kCmPerM), 2).c_str(), fmt(e.rot_err_deg.mean()).c_str());
  std::printf("inliers at gt %s at est %s | mean sq err/inlier gt %s est %s\n", fmt(e.inliers_gt.mean(), 1).c_str(),
              fmt(e.inliers_est.mean(), 1).c_str(), fmt(e.mse_gt_px2.mean()).c_str(),
              fmt(e.mse_est_px2.mean()).c_str());
  std::printf("flow: measured mean %s gt mean %s slope %s (|e|<1px: %s)\n", fmt(f.measured_px.mean()).c_str(),
              fmt(f.gt_px.mean()).c_str(), fmt(f.all.slope()).c_str(), fmt(f.robust.slope()).c_str());
  std::printf("disparity signed: median %s px, mean of |e|<1: %s px (relative %s)\n",
              fmt(q.disparity_signed.median()).c_str(), fmt(q.disparity_robust_px.mean()).c_str(),
              pct(q.disparity_robust_rel.mean(), 2).c_str());
  for (int b = 0; b < kFlowBins; ++b) {
    const SlopeFit& bin = f.by_gt_flow[static_cast<std::size_t>(b)];
    std::printf("  gt flow %-6s px: n %llu slope %s\n", bin_name(b).c_str(), static_cast<unsigned long long>(bin.n),
                fmt(bin.slope()).c_str());
  }
  const auto [a_cur, a_prev] = f.two_interval.slopes();
  std::printf("mf = %s * gt_flow_cur + %s * gt_flow_prev (n %llu)\n", fmt(a_cur).c_str(), fmt(a_prev).c_str(),
              static_cast<unsigned long long>(f.two_interval.n));
  const BadRate& at_jump = q.disparity_at_discontinuity;
  std::printf("depth-discontinuity patches: %s of quads; bad disparity (>%.0fpx) there %s, elsewhere %s\n",
              pct(ratio(static_cast<double>(at_jump.quads), with_truth)).c_str(), kBadDisparityPx,
              pct(at_jump.rate()).c_str(), pct(q.disparity_elsewhere.rate()).c_str());
  std::printf("signed disparity error histogram [%d..%d) px:", kHistogramMinPx, kHistogramMinPx + kHistogramBins);
  const auto histogram = signed_histogram(q.disparity_signed.values);
  for (int b = 0; b < kHistogramBins; ++b) {
    std::printf(" %d:%llu", kHistogramMinPx + b,
                static_cast<unsigned long long>(histogram[static_cast<std::size_t>(b)]));
  }
  std::printf("\n");
  print_percentiles("cur_left", q.cur_left_abs);
  print_percentiles("cur_right", q.cur_right_abs);
  print_percentiles("disparity", q.disparity_abs);
}

Json summary_json(Summary& s) {
  QuadErrors& q = s.quad;
  FlowStats& f = s.flow;
  const EstimateErrors& e = s.estimate;
  const auto with_truth = static_cast<double>(q.quads - q.without_truth);
  Json bins = Json::array();
  for (int b = 0; b < kFlowBins; ++b) {
    const SlopeFit& bin = f.by_gt_flow[static_cast<std::size_t>(b)];
    bins.push_back(Json{{"gt_flow_px", bin_name(b)}, {"n", bin.n}, {"slope", js(bin.slope())}});
  }
  const auto [a_cur, a_prev] = f.two_interval.slopes();
  Json j;
  j["frames"] = s.frames;
  j["quads"] = q.quads;
  j["quads_per_frame"] = js(ratio(static_cast<double>(q.quads), static_cast<double>(s.frames)));
  j["quads_without_gt"] = q.without_truth;
  j["estimate"] = {{"frames", e.frames},
                   {"ok", e.ok},
                   {"mean_t_gt_cm", js(scaled(e.t_gt_m.mean(), kCmPerM))},
                   {"mean_t_est_cm", js(scaled(e.t_est_m.mean(), kCmPerM))},
                   {"mean_t_err_cm", js(scaled(e.t_err_m.mean(), kCmPerM))},
                   {"mean_rot_err_deg", js(e.rot_err_deg.mean())},
                   {"mean_inliers_gt", js(e.inliers_gt.mean())},
                   {"mean_inliers_est", js(e.inliers_est.mean())},
                   {"mean_sq_err_per_inlier_gt_px2", js(e.mse_gt_px2.mean())},
                   {"mean_sq_err_per_inlier_est_px2", js(e.mse_est_px2.mean())}};
  j["cur_left_error"] = {
      {"along_flow_mean_px", js(q.along_flow_px.mean())},
      {"along_flow_rms_px", js(q.along_flow_px.rms())},
      {"across_flow_rms_px", js(q.across_flow_px.rms())},
      {"along_flow_quads", q.along_flow_px.n},
      {"mean_gt_flow_of_those_px", js(q.gt_flow_moving_px.mean())},
      {"above_2px",
       js(ratio(static_cast<double>(std::count_if(q.cur_left_abs.values.begin(), q.cur_left_abs.values.end(),
                                                  [](double x) { return x > kBadErrorPx; })),
                with_truth))},
      {"abs_px", percentiles_json(q.cur_left_abs)}};
  j["cur_right_error"] = {{"rms_px", js(q.cur_right_px.rms())}, {"abs_px", percentiles_json(q.cur_right_abs)}};
  j["disparity_error"] = {
      {"mean_px", js(q.disparity_px.mean())},
      {"rms_px", js(q.disparity_px.rms())},
      {"signed_median_px", js(q.disparity_signed.median())},
      {"robust_mean_px", js(q.disparity_robust_px.mean())},
      {"robust_mean_relative", js(q.disparity_robust_rel.mean())},
      {"robust_quads", q.disparity_robust_px.n},
      {"depth_discontinuity_quads", q.disparity_at_discontinuity.quads},
      {"bad_rate_at_depth_discontinuity", js(q.disparity_at_discontinuity.rate())},
      {"bad_rate_elsewhere", js(q.disparity_elsewhere.rate())},
      {"signed_histogram", {{"min_px", kHistogramMinPx}, {"counts", signed_histogram(q.disparity_signed.values)}}},
      {"abs_px", percentiles_json(q.disparity_abs)}};
  j["flow"] = {{"measured_mean_px", js(f.measured_px.mean())},
               {"gt_mean_px", js(f.gt_px.mean())},
               {"slope", js(f.all.slope())},
               {"slope_robust", js(f.robust.slope())},
               {"slope_by_gt_flow", bins},
               {"two_interval", {{"n", f.two_interval.n}, {"gt_flow_cur", js(a_cur)}, {"gt_flow_prev", js(a_prev)}}},
               {"moving", f.moving},
               {"stuck_fraction", js(ratio(static_cast<double>(f.stuck), static_cast<double>(f.moving)))}};
  return j;
}

void print_step(std::int64_t t_us, const SE3& gt, const estimation::MotionEstimate& me, std::size_t quads) {
  if (!me.ok()) {
    std::printf("t=%.3f estimate %s (%zu quads)\n", static_cast<double>(t_us) * 1e-6,
                std::string(estimation::status_name(me.status)).c_str(), quads);
    return;
  }
  const Vec3 a = gt.translation() * kCmPerM, b = me.T_cur_prev.translation() * kCmPerM;
  const Vec3 ra = gt.so3().log() * kRadToDeg, rb = me.T_cur_prev.so3().log() * kRadToDeg;
  std::printf(
      "t=%.3f gt (%.2f %.2f %.2f) est (%.2f %.2f %.2f) cm | rot gt (%.3f %.3f %.3f) est (%.3f %.3f %.3f) deg"
      " inl %zu/%zu rmse %.2f\n",
      static_cast<double>(t_us) * 1e-6, a.x(), a.y(), a.z(), b.x(), b.y(), b.z(), ra.x(), ra.y(), ra.z(), rb.x(),
      rb.y(), rb.z(), me.inlier_indices.size(), quads, me.rmse_px);
}

// ------------------------------------------------------------------------------------------------
// The replay.

struct Options {
  std::string config;
  std::string input;
  std::string prior = "oracle";
  int events_per_estimate = 0;  // 0: the config's
  std::vector<std::string> overrides;
  bool steps = false;
  std::string json;
};

class Replay {
 public:
  Replay(const Options& opt, const config::RunConfig& cfg, const io::OpenedSequence& seq, const SimGroundTruth& gt)
      : opt_(opt),
        cfg_(cfg),
        gt_(gt),
        frontend_(seq.rig, left_lut(seq), right_lut(seq), cfg.frontend),
        cam_(frontend_.rectified_camera()) {}

  // Feeds one chunk, making a frame after every N left events.
  void process(const StereoEventChunk& chunk) {
    const EventChunk& L = chunk.left;
    const EventChunk& R = chunk.right;
    const auto n_per_frame = static_cast<std::size_t>(cfg_.pipeline.trigger.events_per_estimate);
    std::size_t lpos = 0, rpos = 0;
    for (;;) {
      const std::size_t need = n_per_frame - since_frame_;
      if (lpos + need > L.size()) {
        since_frame_ += L.size() - lpos;
        frontend_.process(CameraId::Left, L, lpos, L.size());
        frontend_.process(CameraId::Right, R, rpos, R.size());
        return;
      }
      const std::int64_t t_us = L.t_us[lpos + need - 1] + 1;
      // Every left event with t < t_us (those with the N-th event's timestamp too) precedes the frame.
      std::size_t lend = lpos + need;
      while (lend < L.size() && L.t_us[lend] < t_us) ++lend;
      std::size_t rend = rpos;
      while (rend < R.size() && R.t_us[rend] < t_us) ++rend;
      frontend_.process(CameraId::Left, L, lpos, lend);
      frontend_.process(CameraId::Right, R, rpos, rend);
      lpos = lend;
      rpos = rend;
      since_frame_ = 0;
      frame(t_us);
    }
  }

  [[nodiscard]] Summary& summary() noexcept { return summary_; }

 private:
  static RectificationLut left_lut(const io::OpenedSequence& seq) {
    return seq.left_map ? *seq.left_map
                        : RectificationLut(seq.rig.left, seq.rig.R_rect_left, seq.rig.K_rect, seq.rig.rect_size);
  }
  static RectificationLut right_lut(const io::OpenedSequence& seq) {
    return seq.right_map ? *seq.right_map
                         : RectificationLut(seq.rig.right, seq.rig.R_rect_right, seq.rig.K_rect, seq.rig.rect_size);
  }

  void frame(std::int64_t t_us) {
    const std::uint64_t frame_index = frame_index_++;
    std::optional<SE3> T_cur_prev;
    if (t_prev_us_) T_cur_prev = gt_.T_world_rect(t_us).inverse() * gt_.T_world_rect(*t_prev_us_);
    const bool oracle = opt_.prior == "oracle" && T_cur_prev;
    const frontend::FrameResult fr = frontend_.make_frame(t_us, oracle ? &*T_cur_prev : nullptr);
    if (T_cur_prev) {
      ++summary_.frames;
      evaluate_estimate(t_us, frame_index, fr.quads, *T_cur_prev);
      evaluate_quads(fr.quads, *t_prev_us_, *T_cur_prev);
      t_prev_prev_us_ = t_prev_us_;
    }
    t_prev_us_ = t_us;
  }

  void evaluate_estimate(std::int64_t t_us, std::uint64_t frame_index, const std::vector<QuadMatch>& quads,
                         const SE3& T_gt) {
    EstimateErrors& e = summary_.estimate;
    Rng rng = Rng::derive(cfg_.random_seed, "ransac", frame_index);
    const estimation::MotionEstimate me = estimation::estimate_motion(quads, cam_, cfg_.estimation, rng, SE3());
    ++e.frames;
    if (opt_.steps) print_step(t_us, T_gt, me, quads.size());
    if (!me.ok()) return;
    ++e.ok;
    const PoseScore at_gt = score_pose(quads, cam_, T_gt);
    const PoseScore at_est = score_pose(quads, cam_, me.T_cur_prev);
    e.mse_gt_px2.add(at_gt.mean_sq_px2());
    e.mse_est_px2.add(at_est.mean_sq_px2());
    e.inliers_gt.add(at_gt.inliers);
    e.inliers_est.add(at_est.inliers);
    e.t_gt_m.add(T_gt.translation().norm());
    e.t_est_m.add(me.T_cur_prev.translation().norm());
    e.t_err_m.add((me.T_cur_prev.translation() - T_gt.translation()).norm());
    e.rot_err_deg.add((me.T_cur_prev.so3() * T_gt.so3().inverse()).angle() * kRadToDeg);
  }

  void evaluate_quads(const std::vector<QuadMatch>& quads, std::int64_t t_prev_us, const SE3& T_cur_prev) {
    const SE3 T_world_prev = gt_.T_world_rect(t_prev_us);
    std::optional<SE3> T_pp_prev;  // previous frame -> the frame before it
    if (t_prev_prev_us_) T_pp_prev = gt_.T_world_rect(*t_prev_prev_us_).inverse() * T_world_prev;
    for (const QuadMatch& q : quads) {
      ++summary_.quad.quads;
      const std::optional<Vec3> X = gt_.point_on_ray(cam_, T_world_prev, q.prev_left);
      if (!X) {
        ++summary_.quad.without_truth;
        continue;
      }
      const Vec3 X_cur = T_cur_prev * *X;
      QuadTruth truth{*X,
                      cam_.f * cam_.baseline_m / X->z(),
                      cam_.project_left(X_cur),
                      cam_.project_right(X_cur),
                      Vec2::Zero(),
                      std::nullopt};
      truth.flow = truth.cur_left - q.prev_left;
      if (T_pp_prev) truth.flow_prev_interval = q.prev_left - cam_.project_left(*T_pp_prev * *X);
      truth.depth_discontinuity = gt_.near_depth_discontinuity(cam_, T_world_prev, q.prev_left);
      add_quad(q, truth, &summary_.quad, &summary_.flow);
    }
  }

  const Options& opt_;
  const config::RunConfig& cfg_;
  const SimGroundTruth& gt_;
  frontend::StereoFrontend frontend_;
  RectifiedStereoCamera cam_;
  std::size_t since_frame_ = 0;  // left events fed since the last frame
  std::uint64_t frame_index_ = 0;
  std::optional<std::int64_t> t_prev_us_, t_prev_prev_us_;
  Summary summary_;
};

int run(const Options& opt) {
  config::RunConfig cfg = config::load_run_config(opt.config, opt.overrides);
  cfg.input.path = opt.input;
  if (opt.events_per_estimate > 0) cfg.pipeline.trigger.events_per_estimate = opt.events_per_estimate;
  if (!fs::is_regular_file(fs::path(opt.input) / "sim.json")) {
    throw IoError(opt.input + ": no sim.json; --input must be a directory written by `esvo-cli simulate`");
  }
  const io::OpenedSequence seq = io::open_sequence(cfg.input);
  const SimGroundTruth gt(opt.input, seq.rig.R_rect_left);

  Replay replay(opt, cfg, seq, gt);
  io::ChunkCursor cursor(*seq.source, cfg.input.read_chunk_us, seq.window);
  StereoEventChunk chunk;
  while (cursor.next(&chunk)) replay.process(chunk);

  Summary& s = replay.summary();
  print_summary(s);
  if (!opt.json.empty()) {
    Json j;
    j["tool"] = "vo_ground_truth_errors_bench";
    j["config"] = opt.config;
    j["input"] = opt.input;
    j["prior"] = opt.prior;
    j["events_per_estimate"] = cfg.pipeline.trigger.events_per_estimate;
    j["random_seed"] = cfg.random_seed;
    j["overrides"] = opt.overrides;
    j["summary"] = summary_json(s);
    io::write_file_atomic(opt.json, j.dump(2) + "\n");
  }
  return cli::kExitOk;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "Diagnostic: frontend quad errors and frame-to-frame motion errors against the simulator's "
      "ground truth, on a sequence written by `esvo-cli simulate` (not a timing benchmark)."};
  Options opt;
  app.add_option("--config,-c", opt.config, "Run config (JSON)")->required()->check(CLI::ExistingFile);
  app.add_option("--input,-i", opt.input, "Simulated sequence directory (with sim.json)")
      ->required()
      ->check(CLI::ExistingDirectory);
  app.add_option("--prior", opt.prior, "Frontend motion prediction: oracle (GT) or identity")
      ->check(CLI::IsMember({"oracle", "identity"}))
      ->capture_default_str();
  app.add_option("--events-per-estimate", opt.events_per_estimate,
                 "Left events per frame (default: /pipeline/trigger/events_per_estimate)")
      ->check(CLI::PositiveNumber);
  app.add_option("--set", opt.overrides, "Override a config field: /json/pointer=value (repeatable)");
  app.add_flag("--steps", opt.steps, "Print one line per frame");
  app.add_option("--json", opt.json, "Write the summary numbers to this JSON file");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? cli::kExitOk : cli::kExitUsage;
  }
  try {
    return run(opt);
  } catch (const ConfigError& e) {
    std::cerr << "vo_ground_truth_errors_bench: " << e.what() << "\n";
    return cli::kExitUsage;
  } catch (const IoError& e) {
    std::cerr << "vo_ground_truth_errors_bench: input error: " << e.what() << "\n";
    return cli::kExitData;
  } catch (const DataError& e) {
    std::cerr << "vo_ground_truth_errors_bench: data error: " << e.what() << "\n";
    return cli::kExitData;
  } catch (const std::exception& e) {
    std::cerr << "vo_ground_truth_errors_bench: internal error: " << e.what() << "\n";
    return cli::kExitInternal;
  }
}
