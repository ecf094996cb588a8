#pragma once
// FrameObserver: an optional look at single estimates (for pictures of a frame, `run --debug-frames`).
// VisualOdometry asks wants() / wants_failed() at the start of an estimate, copies what the snapshot
// needs only when the answer may be yes, and calls on_frame() at the end of the estimate, while the
// frontend's event maps are still at the frame's time. Observing never changes results.

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/pipeline/odometry.hpp"

namespace esvo::pipeline {

// A rectified time surface: width x height values in [0, 1], row-major (index v * width + u); the
// smoothed values the matchers read (0 on the one-pixel border box3 smoothing cannot fill).
struct SurfaceImage {
  int width = 0;
  int height = 0;
  std::vector<float> values;
};

// A stereo feature's rectified positions in the two images.
struct StereoPair {
  Vec2 left = Vec2::Zero();
  Vec2 right = Vec2::Zero();
};

struct FrameSnapshot {
  std::uint64_t estimate_index = 0;  // 0-based line of estimates.jsonl
  std::int64_t reference_t_us = 0;   // time of the reference this estimate was matched against (0: none yet)
  EstimateRecord record;             // what estimates.jsonl reports of the estimate
  RectifiedStereoCamera camera;
  SurfaceImage surface_left, surface_right;  // at record.t_us
  // The stereo features of the reference this frame was matched against (at the reference's time).
  std::vector<StereoPair> reference;
  std::vector<QuadMatch> quads;           // the circular matches (prev_* = reference positions)
  std::vector<std::uint32_t> inliers;     // final RANSAC inliers, indices into quads
  SE3 T_cur_ref_prior;                    // the constant-velocity prediction the temporal search used
  std::optional<SE3> T_cur_ref_estimate;  // the motion RANSAC + Gauss-Newton found (ok estimates)
};

class FrameObserver {
 public:
  virtual ~FrameObserver() = default;
  // Whether estimate `estimate_index` is wanted whatever its outcome (cheap: asked before copying).
  [[nodiscard]] virtual bool wants(std::uint64_t estimate_index) = 0;
  // Whether every failed estimate is wanted (its status is known only at the end of the estimate).
  [[nodiscard]] virtual bool wants_failed() = 0;
  virtual void on_frame(const FrameSnapshot& snapshot) = 0;
};

// Where the reference stereo pair (left, right) projects in the current left image under T_cur_ref,
// triangulated from its disparity; nullopt for a disparity <= 0 or a point behind the camera.
[[nodiscard]] std::optional<Vec2> project_reference(const StereoPair& reference, const RectifiedStereoCamera& camera,
                                                    const SE3& T_cur_ref) noexcept;

}  // namespace esvo::pipeline
