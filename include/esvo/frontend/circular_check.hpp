#pragma once
// Step 4 of the frontend: the circular check. A match is kept only if the loop
// L(t-dt) -> L(t) -> R(t) -> R(t-dt) -> L(t-dt) closes: corner mode (circular_match), and dense tracking
// (StereoFrontend, through loop_closes).

#include <cstdint>
#include <vector>

#include "esvo/frontend/features.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/temporal_matching.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo::frontend {

// The squared distance [px^2] between the two positions of one point that the two ways around the loop
// reach, and whether the loop closes: that distance within max_loop_error_px (NaN: closes, never ranks).
[[nodiscard]] inline double loop_error_sq(const Vec2& a, const Vec2& b) noexcept { return (a - b).squaredNorm(); }
[[nodiscard]] inline bool loop_closes(double error_sq, const CircularMatchConfig& circular) noexcept {
  return !(error_sq > circular.max_loop_error_px * circular.max_loop_error_px);
}

// The quad of a kept loop: the previous stereo feature and the current positions; `id` orders the quads.
[[nodiscard]] QuadMatch quad_of(const StereoFeature& prev, const Vec2& cur_left, const Vec2& cur_right,
                                std::uint32_t id) noexcept;

struct CircularResult {
  std::vector<QuadMatch> quads;        // ordered by current left feature index
  std::uint32_t temporal_matches = 0;  // previous features with a forward left match L(t-dt) -> L(t)
};

// Loop L(t) -> R(t) (the current stereo match) -> R(t-dt) (best previous right within search_radius
// of its predicted position) -> L(t-dt) (its stereo partner) -> L(t) (best current left feature
// within search_radius of the predicted position); kept if the loop ends within max_loop_error_px of
// the start. At most one quad per previous feature (smallest loop error, then lowest index).
[[nodiscard]] CircularResult circular_match(const std::vector<StereoFeature>& prev,
                                            const std::vector<PredictedFeature>& predicted,
                                            const std::vector<FeaturePoint>& cur_left,
                                            const std::vector<StereoFeature>& cur, const TemporalMatchConfig& temporal,
                                            const CircularMatchConfig& circular);

}  // namespace esvo::frontend
