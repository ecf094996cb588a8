#include "esvo/pipeline/frame_observer.hpp"

#include <algorithm>

#include "esvo/estimation/motion_estimator.hpp"
#include "esvo/frontend/stereo_frontend.hpp"

namespace esvo::pipeline {

std::optional<Vec2> project_reference(const StereoPair& reference, const RectifiedStereoCamera& camera,
                                      const SE3& T_cur_ref) noexcept {
  const double disparity = reference.left.x() - reference.right.x();
  if (!(disparity > 0.0)) return std::nullopt;
  const Vec3 p = T_cur_ref * camera.triangulate(reference.left, disparity);
  if (!(p.z() > 0.0)) return std::nullopt;
  const Vec2 px = camera.project_left(p);
  if (!px.allFinite()) return std::nullopt;
  return px;
}

namespace {

// The whole rectified surface of one camera at t_us (the matchers compute it only around features).
SurfaceImage render_surface(const frontend::StereoFrontend& frontend, CameraId camera, std::int64_t t_us) {
  const frontend::RectifiedTimeSurface& surface = frontend.surface(camera);
  SurfaceImage image;
  image.width = surface.rect_size().width_px;
  image.height = surface.rect_size().height_px;
  image.values.assign(static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height), 0.0F);
  const int border = surface.margin() - frontend::kPatchRadius;  // values() leaves it out (0)
  if (image.width <= 2 * border || image.height <= 2 * border) return image;
  const frontend::SurfaceView view =
      surface.values(frontend.maps(camera), t_us, border, border, image.width - 1 - border, image.height - 1 - border);
  for (int v = border; v < image.height - border; ++v) {
    const float* row = view.at(border, v);
    std::copy(row, row + (image.width - 2 * border),
              image.values.begin() + static_cast<std::ptrdiff_t>(v) * image.width + border);
  }
  return image;
}

}  // namespace

// VisualOdometry's observation steps (called from trigger() and estimate() when an observer is set).

void VisualOdometry::begin_observation() {
  snapshot_.reset();
  if (!(observer_->wants(estimate_index_) || observer_->wants_failed())) return;
  snapshot_ = std::make_unique<FrameSnapshot>();
  snapshot_->estimate_index = estimate_index_;
  snapshot_->reference_t_us = ref_t_us_;
  // The reference make_frame() is about to match against (and may then replace).
  for (const frontend::StereoFeature& f : frontend_->previous_features())
    snapshot_->reference.push_back({f.left, f.right});
}

void VisualOdometry::observe_motion(const estimation::MotionEstimate& me) {
  snapshot_->inliers = me.inlier_indices;
  if (me.ok()) snapshot_->T_cur_ref_estimate = me.T_cur_prev;
}

void VisualOdometry::end_observation(const frontend::FrameResult& frame, const SE3& prior, const EstimateRecord& rec) {
  const std::unique_ptr<FrameSnapshot> snapshot = std::move(snapshot_);
  const bool wanted =
      observer_->wants(snapshot->estimate_index) || (rec.kind == EstimateKind::Failed && observer_->wants_failed());
  if (!wanted) return;
  snapshot->record = rec;
  snapshot->camera = frontend_->rectified_camera();
  snapshot->surface_left = render_surface(*frontend_, CameraId::Left, rec.t_us);
  snapshot->surface_right = render_surface(*frontend_, CameraId::Right, rec.t_us);
  snapshot->quads = frame.quads;
  snapshot->T_cur_ref_prior = prior;
  observer_->on_frame(*snapshot);
}

}  // namespace esvo::pipeline
