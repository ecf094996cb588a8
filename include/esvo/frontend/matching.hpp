#pragma once
// Feature selection (dedup + bucketing), stereo matching along rectified rows, temporal matching and
// the circular (quad) check. Positions are rectified pixels; every loop runs in index order and ties
// keep the earlier candidate, so results are deterministic.

#include <cstdint>
#include <optional>
#include <vector>

#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo::frontend {

// A feature of one camera at one estimate time: its rectified position, the integer centre of its
// descriptor (the rounded position) and the descriptor.
struct FeaturePoint {
  Vec2 pos = Vec2::Zero();
  int uc = 0;
  int vc = 0;
  Descriptor desc{};
  RawPatch raw{};
};

// A stereo match L(t) <-> R(t). `left_index` indexes the frame's left features.
struct StereoFeature {
  Vec2 left = Vec2::Zero();
  Vec2 right = Vec2::Zero();
  Descriptor desc_left{};
  Descriptor desc_right{};
  RawPatch raw_left{};
  RawPatch raw_right{};
  std::uint32_t left_index = 0;
  double score = 0.0;
  [[nodiscard]] double disparity_px() const noexcept { return left.x() - right.x(); }
};

struct DisparityRange {
  double min_px = 0.0;
  double max_px = 0.0;
};
// [f b / max_depth, f b / min_depth].
[[nodiscard]] DisparityRange disparity_range(const RectifiedStereoCamera& cam, const StereoMatchConfig& config) noexcept;

// Dedup (nothing accepted within dedup_radius_px) and bucketing (at most max_per_bucket accepted per
// bucket_size_px cell). Candidates are offered best first (newest first); the first ones win.
// Allocates only at construction.
class FeatureSelector {
 public:
  FeatureSelector() = default;
  FeatureSelector(SensorSize rect_size, const FeatureConfig& config);
  void clear();
  // False if `p` is within the dedup radius of an accepted point or (with bucketing) its bucket is full.
  [[nodiscard]] bool admits(const Vec2& p, bool bucketing) const noexcept;
  void accept(const Vec2& p);
  [[nodiscard]] std::size_t accepted() const noexcept { return points_.size(); }

 private:
  [[nodiscard]] int cell_of(const Vec2& p, int* cx, int* cy) const noexcept;
  [[nodiscard]] int bucket_of(const Vec2& p) const noexcept;
  SensorSize size_;
  double radius_ = 0.0;
  double cell_px_ = 1.0;
  int cells_x_ = 0, cells_y_ = 0;
  int bucket_px_ = 1;
  int buckets_x_ = 0, buckets_y_ = 0;
  int max_per_bucket_ = 0;
  std::vector<std::int32_t> head_;       // per dedup cell: first accepted point, -1 if none
  std::vector<std::int32_t> next_;       // per accepted point
  std::vector<Vec2> points_;
  std::vector<std::int32_t> touched_;    // dedup cells to reset
  std::vector<std::uint16_t> bucket_count_;
};

// Scratch buffers of the dense row search (reused, no allocation per call once warm).
struct DenseRowScratch {
  std::vector<float> raw;
  std::vector<float> block;
  std::vector<double> scores;
  std::vector<double> hsum, hsq, win_sum, win_sq;  // window sums of the block (fast ZNCC)
  std::vector<float> dots;  // descriptor . window dot products of one row of candidates
};

// Dense search of the right time surface along the rectified row(s) of `left` (|dv| <= max_row_diff
// in whole pixels, integer disparities in `range`), best ZNCC >= min_zncc, sub-pixel (config.subpixel)
// by LK or a parabola fit through the neighbouring disparities.
[[nodiscard]] std::optional<StereoFeature> match_dense_row(const FeaturePoint& left, std::uint32_t left_index,
                                                           const RectifiedTimeSurface& right_surface,
                                                           const ArcStarDetector& right_maps, std::int64_t t_us,
                                                           const DisparityRange& range,
                                                           const StereoMatchConfig& config,
                                                           DenseRowScratch* scratch);

// Corner-to-corner: the best right feature with |dv| <= max_row_diff and disparity in `range`.
[[nodiscard]] std::optional<StereoFeature> match_corner_row(const FeaturePoint& left, std::uint32_t left_index,
                                                            const std::vector<FeaturePoint>& right,
                                                            const DisparityRange& range,
                                                            const StereoMatchConfig& config);

// How match_dense_window searches.
struct DenseWindowOptions {
  int radius_px = 6;  // half-side of the square of centres around the (rounded) prediction
  // > 0 and < radius_px (approximate, faster): the square of this half-side is searched first; its
  // best stands unless it lies on a side of it that the full square extends beyond, or nothing in it
  // reaches min_zncc: then the full square decides as without it. 0 = the full square only.
  int near_radius_px = 0;
  double min_zncc = 0.8;
  bool subpixel = false;
  SubpixelMethod method = SubpixelMethod::Parabola;
  // > 1 (approximate, faster): the positions (cu + s i, cv + s j) are scored first, then the
  // full-resolution neighbourhood +-(s - 1) in u and v of their best decides (ties: the first in
  // raster order); s is clamped to radius_px. Everything after is as with s = 1.
  int stride = 1;
  int lk_max_iterations = kLkMaxIterations;  // LK steps at most
  double lk_min_step_px = kLkMinStepPx;      // LK stops on a step |dx| + |dy| below this
};

// Dense 2D search: the position among the centres around `center` (DenseWindowOptions) whose
// time-surface patch has the best ZNCC with `desc` (>= min_zncc), sub-pixel when `subpixel` (LK, or
// parabola fits in x and y). `out_desc` / `out_raw` (optional) receive the patch at the best integer
// position.
// With `ssd_raw` given, the best position is the one of least SSD to that raw patch instead (ZNCC's
// affine invariance makes the static, merely decayed part of a patch match at zero motion; SSD does
// not), and the ZNCC there must still reach min_zncc.
[[nodiscard]] std::optional<Vec2> match_dense_window(const Descriptor& desc, const Vec2& center,
                                                     const RectifiedTimeSurface& surface, const ArcStarDetector& maps,
                                                     std::int64_t t_us, const DenseWindowOptions& options,
                                                     DenseRowScratch* scratch, Descriptor* out_desc = nullptr,
                                                     const RawPatch* ssd_raw = nullptr, RawPatch* out_raw = nullptr);

// Lucas-Kanade refinement: the shift (dx, dy) of the 5x5 window whose top-left sample is (q0, r0) in
// `block` (cols x rows) minimising sum_i (a * I(x_i + shift) + b - desc_i)^2 with I bilinear, by
// Gauss-Newton from zero (dy fixed at 0 unless `two_d`). False if it leaves |shift| <= 1 or the
// window +-2 px leaves the block, or the system is degenerate.
[[nodiscard]] bool refine_lk(const Descriptor& desc, const float* block, int cols, int rows, int q0, int r0, bool two_d,
                             Vec2* shift) noexcept;

// The same on raw time-surface values, without gain or offset: minimises sum_i (I(x_i + shift) - raw_i)^2.
// A time surface moved at constant velocity is the old one shifted, values unchanged
// (tau_cur(x + v dt) = tau_prev(x)); a gain would also absorb any shift of an exponential trail
// (exp(a (x + s)) = e^(a s) exp(a x)), so the gain-invariant fit slides towards its start (the
// zero-motion bias of ZNCC on time surfaces). Used by temporal matching with score = ssd.
[[nodiscard]] bool refine_lk_raw(const RawPatch& raw, const float* block, int cols, int rows, int q0, int r0,
                                 Vec2* shift) noexcept;

// The previous frame's stereo features with their predicted positions in the current frame.
struct PredictedFeature {
  Vec2 left = Vec2::Zero();
  Vec2 right = Vec2::Zero();
  bool valid = false;  // false: the point falls behind the camera under the predicted motion
};

// Predicted positions: X triangulated from the previous stereo pair, moved by T_cur_prev, projected;
// expressed as the previous positions plus the predicted image motion (identity -> unchanged).
[[nodiscard]] std::vector<PredictedFeature> predict_features(const std::vector<StereoFeature>& prev,
                                                             const RectifiedStereoCamera& cam,
                                                             const SE3* T_cur_prev);

struct CircularResult {
  std::vector<QuadMatch> quads;       // ordered by current left feature index
  std::uint32_t temporal_matches = 0; // previous features with a forward left match L(t-dt) -> L(t)
};

// Loop L(t) -> R(t) (the current stereo match) -> R(t-dt) (best previous right within search_radius
// of its predicted position) -> L(t-dt) (its stereo partner) -> L(t) (best current left feature
// within search_radius of the predicted position); kept if the loop ends within max_loop_error_px of
// the start. At most one quad per previous feature (smallest loop error, then lowest index).
[[nodiscard]] CircularResult circular_match(const std::vector<StereoFeature>& prev,
                                            const std::vector<PredictedFeature>& predicted,
                                            const std::vector<FeaturePoint>& cur_left,
                                            const std::vector<StereoFeature>& cur,
                                            const TemporalMatchConfig& temporal,
                                            const CircularMatchConfig& circular);

}  // namespace esvo::frontend
