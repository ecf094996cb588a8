#pragma once
// Step 2 of the frontend: stereo matching L(t) <-> R(t) along the rectified rows, by a dense search of
// the right time surface (ZNCC, window_search.hpp's argmax) or among the right corners.

#include <cstdint>
#include <optional>
#include <vector>

#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/features.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/geometry/stereo_rig.hpp"

namespace esvo::frontend {

struct DisparityRange {
  double min_px = 0.0;
  double max_px = 0.0;
};
// [f b / max_depth, f b / min_depth].
[[nodiscard]] DisparityRange disparity_range(const RectifiedStereoCamera& cam,
                                             const StereoMatchConfig& config) noexcept;

// Scratch buffer of the dense searches (reused, no allocation per call once warm): the dot products
// of the descriptor with the windows of a row of candidates.
struct DenseRowScratch {
  std::vector<float> dots;
};

// Dense search of the right time surface along the rectified row(s) of `left` (|dv| <= max_row_diff
// in whole pixels, integer disparities in `range`), best ZNCC >= min_zncc, sub-pixel (config.subpixel)
// by LK or a parabola fit through the neighbouring disparities.
[[nodiscard]] std::optional<StereoFeature> match_dense_row(const FeaturePoint& left, std::uint32_t left_index,
                                                           const RectifiedTimeSurface& right_surface,
                                                           const ArcStarDetector& right_maps, std::int64_t t_us,
                                                           const DisparityRange& range, const StereoMatchConfig& config,
                                                           DenseRowScratch* scratch);

// Corner-to-corner: the best right feature with |dv| <= max_row_diff and disparity in `range`.
[[nodiscard]] std::optional<StereoFeature> match_corner_row(const FeaturePoint& left, std::uint32_t left_index,
                                                            const std::vector<FeaturePoint>& right,
                                                            const DisparityRange& range,
                                                            const StereoMatchConfig& config);

}  // namespace esvo::frontend
