#pragma once
// The features the matchers exchange: a camera's feature with its descriptor, and a stereo match.

#include <cstdint>

#include "esvo/frontend/time_surface.hpp"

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

}  // namespace esvo::frontend
