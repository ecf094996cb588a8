#pragma once
// Configuration of the frontend: event maps + Arc*, time-surface descriptors, matching.
// Defaults: the paper's values where it gives them, our choices otherwise (README "Method choices").

#include <fmt/format.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::frontend {

struct ArcStarConfig {
  std::int64_t filter_us = 50'000;  // kappa of the Arc* filter (reference: 50 ms)
  bool operator==(const ArcStarConfig&) const = default;
};

enum class DescriptorSmoothing { None, Box3 };
inline constexpr config::EnumNames<DescriptorSmoothing, 2> kDescriptorSmoothingNames{
    {{"none", DescriptorSmoothing::None}, {"box3", DescriptorSmoothing::Box3}}};

enum class TimeSurfaceSampling { Nearest, Bilinear };
inline constexpr config::EnumNames<TimeSurfaceSampling, 2> kTimeSurfaceSamplingNames{
    {{"nearest", TimeSurfaceSampling::Nearest}, {"bilinear", TimeSurfaceSampling::Bilinear}}};

struct TimeSurfaceConfig {
  std::int64_t decay_us = 30'000;  // tau = exp(-(t - t_last) / decay)
  DescriptorSmoothing smoothing = DescriptorSmoothing::Box3;
  TimeSurfaceSampling sampling = TimeSurfaceSampling::Nearest;
  bool operator==(const TimeSurfaceConfig&) const = default;
};

struct FeatureConfig {
  std::int64_t corner_window_us = 0;  // 0: all corners since the previous estimate
  double dedup_radius_px = 1.0;
  int bucket_size_px = 16;
  int max_per_bucket = 4;
  int max_buffered_corners = 50'000;  // per camera; the oldest are dropped beyond it (memory bound)
  // A feature's position is its descriptor's centre (the rounded rectified corner position), so that
  // a match of descriptors is a match of positions; false: the unrounded corner position (its
  // rounding, up to 0.5 px per axis, then adds to every temporal match).
  bool snap_to_descriptor = true;
  bool operator==(const FeatureConfig&) const = default;
};

enum class SubpixelMethod { Parabola, Lk };
inline constexpr config::EnumNames<SubpixelMethod, 2> kSubpixelMethodNames{
    {{"parabola", SubpixelMethod::Parabola}, {"lk", SubpixelMethod::Lk}}};

enum class StereoMode { DenseRow, Corners };
inline constexpr config::EnumNames<StereoMode, 2> kStereoModeNames{
    {{"dense_row", StereoMode::DenseRow}, {"corners", StereoMode::Corners}}};

// Gauss-Newton steps of the LK sub-pixel refinement at most, and the step (|dx| + |dy|) under which
// it stops.
inline constexpr int kLkMaxIterations = 6;
inline constexpr double kLkMinStepPx = 1e-3;

struct StereoMatchConfig {
  StereoMode mode = StereoMode::DenseRow;
  double min_depth_m = 0.5;
  double max_depth_m = 10.0;
  double max_row_diff_px = 1.0;
  double min_zncc = 0.8;
  bool subpixel = true;  // dense_row: refine the best integer disparity
  // How the dense row search refines the best integer position: a parabola through the neighbouring
  // scores, or Gauss-Newton (Lucas-Kanade with gain and offset) of the descriptor on the bilinearly
  // interpolated time surface (less biased towards integers).
  SubpixelMethod subpixel_method = SubpixelMethod::Lk;
  // lk: Gauss-Newton steps at most, each also stopping on a step |dx| + |dy| under lk_min_step_px.
  // Fewer / larger: faster, a slowly converging refinement ends earlier.
  int lk_max_iterations = kLkMaxIterations;
  double lk_min_step_px = kLkMinStepPx;
  // dense_row uniqueness: the best score away from the winner (|d - d_best| > 2 px, any row) must stay
  // below this fraction of the winner's (1 = off). Edges along the rows match at many disparities,
  // and the wrong ones are mostly too large (the true ones sit at the near end of the range).
  double max_second_ratio = 1.0;
  // dense_row, approximate speed option (1 = exact search): the disparities are first scored on the
  // grid d_lo, d_lo + s, ... (every row), then the full-resolution neighbourhood +-(s - 1) of the best
  // (every row) decides. The uniqueness test stays on every disparity's score (their dot products are
  // computed for the whole row anyway), more than 2 px from the winner.
  int search_stride = 1;
  bool operator==(const StereoMatchConfig&) const = default;
  // The depth range is not empty.
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    if (max_depth_m > min_depth_m) return {};
    return {config::violated("/max_depth_m", max_depth_m, fmt::format("max_depth_m > min_depth_m ({})", min_depth_m))};
  }
};

enum class TemporalMode { Dense, Corners };
inline constexpr config::EnumNames<TemporalMode, 2> kTemporalModeNames{
    {{"dense", TemporalMode::Dense}, {"corners", TemporalMode::Corners}}};

enum class TemporalScore { Zncc, Ssd };
inline constexpr config::EnumNames<TemporalScore, 2> kTemporalScoreNames{
    {{"zncc", TemporalScore::Zncc}, {"ssd", TemporalScore::Ssd}}};

struct TemporalMatchConfig {
  TemporalMode mode = TemporalMode::Dense;
  TemporalScore score = TemporalScore::Zncc;  // dense mode: what picks the best position
  double search_radius_px = 6.0;              // around the constant-velocity prediction
  double min_zncc = 0.8;
  // dense mode, approximate speed option (1 = exact search): the window is first scored on the grid
  // of step s through the (rounded) prediction, then the full-resolution neighbourhood +-(s - 1) in u
  // and v of the best grid position decides. A stride above the radius acts as the radius (clamped).
  int search_stride = 1;
  // dense mode, approximate speed option (0 = off, the full search): the square of this half-side
  // around the prediction is searched first; the full radius only when its best lies on its border
  // or nothing in it reaches min_zncc (a good prediction then costs (2 r_near + 1)^2 windows).
  double near_radius_px = 0.0;
  // dense mode: sub-pixel refinement of the tracked position (x and y), as StereoMatchConfig's fields
  // do for the row search.
  bool subpixel = true;
  SubpixelMethod subpixel_method = SubpixelMethod::Lk;
  int lk_max_iterations = kLkMaxIterations;
  double lk_min_step_px = kLkMinStepPx;
  bool operator==(const TemporalMatchConfig&) const = default;
  // The near square, when on, lies inside the search square (else it would be the whole search).
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    if (near_radius_px <= 0.0 || near_radius_px < search_radius_px) return {};
    return {config::violated(
        "/near_radius_px", near_radius_px,
        fmt::format("near_radius_px = 0 (off) or near_radius_px < search_radius_px ({})", search_radius_px))};
  }
};

struct CircularMatchConfig {
  double max_loop_error_px = 1.5;
  // Dense tracking: the current stereo match L(t) -> R(t) is searched within this many pixels of
  // the disparity of the two temporal tracks (0: along the whole disparity range).
  double local_disparity_px = 0.0;
  bool operator==(const CircularMatchConfig&) const = default;
};

struct FrontendConfig {
  ArcStarConfig arc_star;
  TimeSurfaceConfig time_surface;
  FeatureConfig features;
  StereoMatchConfig stereo;
  TemporalMatchConfig temporal;
  CircularMatchConfig circular;
  bool operator==(const FrontendConfig&) const = default;
  // The rules of every part, their fields prefixed with the part's key.
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    std::vector<ConfigIssue> issues = config::prefixed("/stereo", stereo.check());
    for (ConfigIssue& i : config::prefixed("/temporal", temporal.check())) issues.push_back(std::move(i));
    return issues;
  }
};

template <class V>
void visit_fields(V& v, ArcStarConfig& c) {
  v.field("filter_us", c.filter_us, "Arc* filter kappa [µs]", config::at_least<std::int64_t>(0));
}
template <class V>
void visit_fields(V& v, TimeSurfaceConfig& c) {
  v.field("decay_us", c.decay_us, "time-surface decay constant [µs]", config::greater_than<std::int64_t>(0));
  v.enumeration("smoothing", c.smoothing, kDescriptorSmoothingNames, "filter under each descriptor sample");
  v.enumeration("sampling", c.sampling, kTimeSurfaceSamplingNames,
                "how a rectified pixel reads the raw maps: nearest raw pixel, or bilinear in tau");
}
template <class V>
void visit_fields(V& v, FeatureConfig& c) {
  v.field("corner_window_us", c.corner_window_us, "corners used: newer than t - window [µs]; 0 = since last estimate",
          config::at_least<std::int64_t>(0));
  v.field("dedup_radius_px", c.dedup_radius_px, "suppress corners closer than this [px]", config::at_least(0.0));
  v.field("bucket_size_px", c.bucket_size_px, "bucket side for spreading features [px]", config::in_range(1, 1024));
  v.field("max_per_bucket", c.max_per_bucket, "features kept per bucket (newest first)", config::in_range(1, 65535));
  v.field("max_buffered_corners", c.max_buffered_corners, "corners kept between estimates per camera (oldest dropped)",
          config::at_least(1));
  v.field("snap_to_descriptor", c.snap_to_descriptor,
          "feature position = its descriptor's centre pixel (else the unrounded corner position)");
}
// The sub-pixel fields that the stereo row search and the temporal window search each have.
template <class V, class C>
void visit_subpixel_fields(V& v, C& c) {
  v.field("subpixel", c.subpixel, "sub-pixel refinement of the best integer position");
  v.enumeration("subpixel_method", c.subpixel_method, kSubpixelMethodNames,
                "parabola: fit through the neighbouring scores; lk: Gauss-Newton on the interpolated time surface");
  v.field("lk_max_iterations", c.lk_max_iterations,
          "lk: Gauss-Newton steps at most (also stops on a step < lk_min_step_px)", config::in_range(1, 50));
  v.field("lk_min_step_px", c.lk_min_step_px, "lk: stop on a step |dx| + |dy| below this [px]",
          config::in_range(0.0, 0.5));
}
template <class V>
void visit_fields(V& v, StereoMatchConfig& c) {
  v.enumeration("mode", c.mode, kStereoModeNames,
                "dense_row: search the right time surface along the row; corners: right corners only");
  v.field("min_depth_m", c.min_depth_m, "nearest depth searched [m] (sets the max disparity)",
          config::greater_than(0.0));
  v.field("max_depth_m", c.max_depth_m, "farthest depth searched [m] (sets the min disparity)",
          config::greater_than(0.0));
  v.field("max_row_diff_px", c.max_row_diff_px, "rectified row tolerance [px]", config::in_range(0.0, 5.0));
  v.field("min_zncc", c.min_zncc, "minimum normalised ZNCC", config::in_range(-1.0, 1.0));
  visit_subpixel_fields(v, c);
  v.field("max_second_ratio", c.max_second_ratio,
          "dense_row: reject if the best score more than 2 px away reaches this fraction of the best (1 = off)",
          config::in_range(0.0, 1.0));
  v.field("search_stride", c.search_stride,
          "dense_row, approximate when > 1: score every s-th disparity, then the +-(s-1) neighbourhood of the best "
          "(1 = exact)",
          config::in_range(1, 16));
}
template <class V>
void visit_fields(V& v, TemporalMatchConfig& c) {
  v.enumeration("mode", c.mode, kTemporalModeNames,
                "dense: search the current time surfaces around the prediction; corners: current corners only");
  v.enumeration("score", c.score, kTemporalScoreNames,
                "dense mode: best position by zncc, or by ssd of the raw patches (zncc must still pass min_zncc)");
  v.field("search_radius_px", c.search_radius_px, "radius around the predicted position [px]",
          config::greater_than(0.0));
  v.field("min_zncc", c.min_zncc, "minimum normalised ZNCC", config::in_range(-1.0, 1.0));
  v.field("search_stride", c.search_stride,
          "dense mode, approximate when > 1: score the window on a grid of step s, then the +-(s-1) neighbourhood "
          "of the best (1 = exact; clamped to the radius)",
          config::in_range(1, 16));
  v.field("near_radius_px", c.near_radius_px,
          "dense mode, approximate when > 0: search this radius around the prediction first and the full radius "
          "only if its best lies on its border or nothing reaches min_zncc (0 = off; ceil, must stay below "
          "search_radius_px to matter)",
          config::in_range(0.0, 64.0));
  visit_subpixel_fields(v, c);
}
template <class V>
void visit_fields(V& v, CircularMatchConfig& c) {
  v.field("max_loop_error_px", c.max_loop_error_px, "the loop must close within this distance [px]",
          config::at_least(0.0));
  v.field("local_disparity_px", c.local_disparity_px,
          "dense tracking: current stereo search within this of the tracks' disparity [px]; 0 = whole range",
          config::at_least(0.0));
}
template <class V>
void visit_fields(V& v, FrontendConfig& c) {
  v.object("arc_star", c.arc_star, "Arc* corner detector");
  v.object("time_surface", c.time_surface, "time-surface descriptors");
  v.object("features", c.features, "feature selection");
  v.object("stereo", c.stereo, "stereo matching L(t) <-> R(t)");
  v.object("temporal", c.temporal, "temporal matching against the previous step");
  v.object("circular", c.circular, "circular (quad) matching check");
}

}  // namespace esvo::frontend
