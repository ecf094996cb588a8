#pragma once
// Step 3 of the frontend: temporal matching. Each previous stereo feature is predicted into the
// current frame (constant velocity), then found by a dense 2D search of the current time surface
// around the prediction (ZNCC, or SSD of the raw patches), refined to sub-pixel.

#include <cstdint>
#include <optional>
#include <vector>

#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/features.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/stereo_matching.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/geometry/stereo_rig.hpp"

namespace esvo::frontend {

// The previous frame's stereo features with their predicted positions in the current frame.
struct PredictedFeature {
  Vec2 left = Vec2::Zero();
  Vec2 right = Vec2::Zero();
  bool valid = false;  // false: the point falls behind the camera under the predicted motion
};

// Predicted positions: X triangulated from the previous stereo pair, moved by T_cur_prev, projected;
// expressed as the previous positions plus the predicted image motion (identity -> unchanged).
[[nodiscard]] std::vector<PredictedFeature> predict_features(const std::vector<StereoFeature>& prev,
                                                             const RectifiedStereoCamera& cam, const SE3* T_cur_prev);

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

}  // namespace esvo::frontend
