#include "esvo/frontend/stereo_frontend.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "esvo/common/check.hpp"
#include "esvo/common/thread_pool.hpp"

namespace esvo::frontend {

StereoFrontend::StereoFrontend(const StereoRig& rig, RectificationLut left_lut, RectificationLut right_lut,
                               const FrontendConfig& config, ThreadPool* pool)
    : config_(config), rect_cam_(RectifiedStereoCamera::from_rig(rig)) {
  left_.lut = std::move(left_lut);
  right_.lut = std::move(right_lut);
  ESVO_CHECK(left_.lut.raw_size() == rig.left.size()) << "left rectification table does not fit the sensor";
  ESVO_CHECK(right_.lut.raw_size() == rig.right.size()) << "right rectification table does not fit the sensor";
  ESVO_CHECK(left_.lut.rect_size() == right_.lut.rect_size()) << "left/right rectified sizes differ";
  ESVO_CHECK(config.features.max_buffered_corners > 0) << "max_buffered_corners";
  // Each camera's maps and surface tables (sensor-sized: at DSEC's size a noticeable part of a short
  // run's serial time), the two cameras at once with a pool.
  auto build = [&](std::size_t i, int) {
    Camera& c = i == 0 ? left_ : right_;
    const SensorSize raw = i == 0 ? rig.left.size() : rig.right.size();
    c.maps = ArcStarDetector(raw, config.arc_star.filter_us);
    c.surface = RectifiedTimeSurface(c.lut, raw, config.time_surface);
  };
  if (pool != nullptr) {
    pool->parallel_for(2, build);
  } else {
    build(0, 0);
    build(1, 0);
  }
  set_thread_pool(pool);
  selector_ = FeatureSelector(left_.lut.rect_size(), config.features);
  disparity_ = disparity_range(rect_cam_, config.stereo);
  const auto cap = static_cast<std::size_t>(config.features.max_buffered_corners);
  left_.corners.reserve(cap);
  right_.corners.reserve(cap);
}

void StereoFrontend::process(CameraId camera, const EventChunk& chunk, std::size_t begin, std::size_t end) {
  finish_reference();  // before the maps change
  process_camera(camera, chunk, begin, end);
}

void StereoFrontend::set_thread_pool(ThreadPool* pool) {
  pool_ = pool;
  worker_scratch_.assign(pool != nullptr ? static_cast<std::size_t>(pool->size()) : 0, {});
}

bool StereoFrontend::parallel() const noexcept { return pool_ != nullptr && pool_->size() > 1; }

void StereoFrontend::process_both(const EventChunk& left, std::size_t left_begin, std::size_t left_end,
                                  const EventChunk& right, std::size_t right_begin, std::size_t right_end) {
  if (left_begin == left_end && right_begin == right_end) return;
  finish_reference();  // before the maps change
  if (!parallel() || left_begin == left_end || right_begin == right_end) {
    if (left_end > left_begin) process_camera(CameraId::Left, left, left_begin, left_end);
    if (right_end > right_begin) process_camera(CameraId::Right, right, right_begin, right_end);
    return;
  }
  if (!detect_left_) {
    pool_->parallel_for(2, [&](std::size_t i, int) {
      if (i == 0) {
        process_camera(CameraId::Left, left, left_begin, left_end);
      } else {
        process_camera(CameraId::Right, right, right_begin, right_end);
      }
    });
    return;
  }
  // The left Arc* costs several times the right camera's map update: its filter runs beside the right
  // camera, then its corner tests split by polarity (ArcStarDetector::filter_range / detect_passed).
  std::size_t left_stop = left_end;
  pool_->parallel_for(2, [&](std::size_t i, int) {
    if (i == 0) {
      for (std::vector<std::uint32_t>& p : passed_) p.clear();
      left_stop = left_.maps.filter_range(left, left_begin, left_end, &passed_);
    } else {
      process_camera(CameraId::Right, right, right_begin, right_end);
    }
  });
  pool_->parallel_for(2, [&](std::size_t p, int) {
    split_corners_[p].clear();
    left_.maps.detect_passed(left, static_cast<int>(p), passed_[p], &split_corners_[p]);
  });
  // Both polarities' corners in event order, as process_range() reports them.
  const std::vector<std::uint32_t>& neg = split_corners_[0];
  const std::vector<std::uint32_t>& pos = split_corners_[1];
  std::size_t a = 0, b = 0;
  while (a < neg.size() || b < pos.size()) {
    const bool take_neg = b == pos.size() || (a < neg.size() && neg[a] < pos[b]);
    add_corner(left_, left, take_neg ? neg[a++] : pos[b++]);
  }
  if (left_stop != left_end) left_.maps.throw_out_of_range(left.x[left_stop], left.y[left_stop]);
}

void StereoFrontend::add_corner(Camera& c, const EventChunk& chunk, std::size_t i) {
  const auto cap = static_cast<std::size_t>(config_.features.max_buffered_corners);
  if (c.corners.size() >= cap) {
    // Drop the oldest half at once (amortised O(1), deterministic).
    const std::size_t drop = (c.corners.size() + 1) / 2;
    c.corners.erase(c.corners.begin(), c.corners.begin() + static_cast<std::ptrdiff_t>(drop));
    c.dropped += drop;
  }
  c.corners.push_back({chunk.t_us[i], chunk.x[i], chunk.y[i]});
}

void StereoFrontend::process_camera(CameraId camera, const EventChunk& chunk, std::size_t begin, std::size_t end) {
  ESVO_CHECK(begin <= end && end <= chunk.size()) << begin << ".." << end << " of " << chunk.size();
  Camera& c = cam(camera);
  if ((camera == CameraId::Right && config_.stereo.mode == StereoMode::DenseRow) ||
      (camera == CameraId::Left && !detect_left_)) {
    // Dense row stereo reads only the right event maps, never its corners: no Arc* test there
    // (the maps are updated exactly as with it; corners_right is then 0). The same on the left
    // while detection is off (set_left_corner_detection()).
    c.maps.update_range(chunk, begin, end);
    return;
  }
  c.maps.process_range(chunk, begin, end, [&](std::size_t i) { add_corner(c, chunk, i); });
}

std::uint32_t StereoFrontend::select_features(Camera& c, std::int64_t lo, std::int64_t t_us, bool bucketing,
                                              std::vector<FeaturePoint>* out) {
  out->clear();
  selector_.clear();
  const SensorSize& rs = c.surface.rect_size();
  const int m = c.surface.margin();
  std::uint32_t in_window = 0;
  // Newest first = the buffer (time order) backwards.
  for (std::size_t k = c.corners.size(); k-- > 0;) {
    const Corner& corner = c.corners[k];
    if (corner.t_us >= t_us) continue;
    if (corner.t_us < lo) break;
    ++in_window;
    const float u = c.lut.raw_to_rect_x(corner.x, corner.y);
    const float v = c.lut.raw_to_rect_y(corner.x, corner.y);
    if (!std::isfinite(u) || !std::isfinite(v)) continue;
    FeaturePoint f;
    f.pos = Vec2(u, v);
    f.uc = static_cast<int>(std::lround(u));
    f.vc = static_cast<int>(std::lround(v));
    if (f.uc < m || f.vc < m || f.uc >= rs.width_px - m || f.vc >= rs.height_px - m) continue;
    if (config_.features.snap_to_descriptor) f.pos = Vec2(f.uc, f.vc);
    if (!selector_.admits(f.pos, bucketing)) continue;
    if (!c.surface.descriptor(c.maps, t_us, f.uc, f.vc, &f.desc, &f.raw)) continue;
    selector_.accept(f.pos);
    out->push_back(f);
  }
  return in_window;
}

std::uint32_t StereoFrontend::finish_reference() {
  if (reference_pending_) {
    reference_pending_ = false;
    // The frame's features, selected now (at the maps and time of its make_frame: process() calls
    // this before the maps change), then their stereo matches.
    if (parallel()) {
      // The left features while the right surface's memo is made for the row searches.
      pool_->parallel_for(2, [&](std::size_t i, int) {
        if (i == 0) {
          select_features(left_, pending_lo_, reference_t_us_, /*bucketing=*/true, &left_features_);
        } else {
          right_.surface.prepare_frame(right_.maps, reference_t_us_);
        }
      });
      match_rows_parallel(left_features_, reference_t_us_, &prev_);
      forget_corners_before(pending_keep_from_);
      return static_cast<std::uint32_t>(prev_.size());
    }
    select_features(left_, pending_lo_, reference_t_us_, /*bucketing=*/true, &left_features_);
    prev_.clear();
    for (std::size_t i = 0; i < left_features_.size(); ++i) {
      std::optional<StereoFeature> m =
          match_dense_row(left_features_[i], static_cast<std::uint32_t>(i), right_.surface, right_.maps,
                          reference_t_us_, disparity_, config_.stereo, &scratch_);
      if (m) prev_.push_back(*m);
    }
    forget_corners_before(pending_keep_from_);
  }
  return static_cast<std::uint32_t>(prev_.size());
}

std::uint32_t StereoFrontend::count_corners(const Camera& c, std::int64_t lo, std::int64_t t_us) noexcept {
  std::uint32_t n = 0;
  for (std::size_t k = c.corners.size(); k-- > 0;) {
    if (c.corners[k].t_us >= t_us) continue;
    if (c.corners[k].t_us < lo) break;
    ++n;
  }
  return n;
}

void StereoFrontend::forget_corners_before(std::int64_t keep_from) noexcept {
  for (Camera* c : {&left_, &right_}) {
    std::size_t n = 0;
    while (n < c->corners.size() && c->corners[n].t_us < keep_from) ++n;
    c->corners.erase(c->corners.begin(), c->corners.begin() + static_cast<std::ptrdiff_t>(n));
  }
}

FrameResult StereoFrontend::make_frame(std::int64_t t_us, const SE3* predicted_T_cur_prev) {
  finish_reference();
  FrameResult result;
  const std::int64_t window = config_.features.corner_window_us;
  std::int64_t lo = std::numeric_limits<std::int64_t>::min();
  if (window > 0) {
    lo = t_us - window;
  } else if (have_frame_) {
    lo = last_frame_us_;
  }
  // This frame's stereo features become the next reference unless the caller retains the old one
  // (keyframe tracking: most frames). Dense temporal tracking reads neither the frame's features nor
  // their stereo matches, so with dense row stereo both are made only once the frame is known to
  // become the reference (finish_reference(), at the same maps and time); circular_match needs them now.
  const bool lazy = defers_references();
  const std::int64_t keep_from = window > 0 ? t_us - window : t_us;  // no later frame selects older corners
  if (lazy) {
    result.stats.corners_left = count_corners(left_, lo, t_us);
  } else {
    result.stats.corners_left = select_features(left_, lo, t_us, /*bucketing=*/true, &left_features_);
    result.stats.features_left = static_cast<std::uint32_t>(left_features_.size());
  }
  if (config_.stereo.mode == StereoMode::Corners) {
    result.stats.corners_right = select_features(right_, lo, t_us, /*bucketing=*/false, &right_features_);
  } else {
    right_features_.clear();  // dense row stereo: no right corners are detected (corners_right = 0)
  }

  cur_.clear();
  if (!lazy && parallel()) {
    if (config_.stereo.mode == StereoMode::DenseRow) right_.surface.prepare_frame(right_.maps, t_us);
    match_rows_parallel(left_features_, t_us, &cur_);
    result.stats.stereo_matches = static_cast<std::uint32_t>(cur_.size());
  } else if (!lazy) {
    for (std::size_t i = 0; i < left_features_.size(); ++i) {
      const auto idx = static_cast<std::uint32_t>(i);
      std::optional<StereoFeature> m =
          config_.stereo.mode == StereoMode::DenseRow
              ? match_dense_row(left_features_[i], idx, right_.surface, right_.maps, t_us, disparity_, config_.stereo,
                                &scratch_)
              : match_corner_row(left_features_[i], idx, right_features_, disparity_, config_.stereo);
      if (m) cur_.push_back(*m);
    }
    result.stats.stereo_matches = static_cast<std::uint32_t>(cur_.size());
  }

  if (have_prev_) {
    const std::vector<PredictedFeature> predicted = predict_features(prev_, rect_cam_, predicted_T_cur_prev);
    if (config_.temporal.mode == TemporalMode::Corners) {
      CircularResult circ = circular_match(prev_, predicted, left_features_, cur_, config_.temporal, config_.circular);
      result.stats.temporal_matches = circ.temporal_matches;
      result.quads = std::move(circ.quads);
    } else if (parallel()) {
      track_dense_parallel(predicted, t_us, &result);
    } else {
      track_dense(predicted, t_us, /*radius_scale=*/1.0, &result);
    }
  }
  result.stats.circular_matches = static_cast<std::uint32_t>(result.quads.size());

  can_retain_ = have_prev_;
  result.stats.reference_deferred = lazy;
  if (lazy) {
    // prev_ (the old reference) is replaced by finish_reference(); the corners of this frame's
    // window are kept until then (or until retain_reference() drops the frame).
    reference_pending_ = true;
    reference_t_us_ = t_us;
    pending_lo_ = lo;
    pending_keep_from_ = keep_from;
  } else {
    std::swap(prev_, cur_);
    forget_corners_before(keep_from);
  }
  have_prev_ = true;
  have_frame_ = true;
  last_frame_us_ = t_us;
  return result;
}

bool StereoFrontend::retain_reference() noexcept {
  if (!can_retain_) return false;
  can_retain_ = false;
  if (reference_pending_) {
    reference_pending_ = false;  // the frame is dropped; prev_ still holds the old reference
    forget_corners_before(pending_keep_from_);
  } else {
    std::swap(prev_, cur_);
  }
  return true;
}

std::optional<FrameResult> StereoFrontend::retrack(const SE3* predicted_T_cur_prev, double radius_scale) {
  // Deferred references: prev_ still holds the reference and the maps are at the frame's time.
  if (!(defers_references() && reference_pending_ && can_retain_)) return std::nullopt;
  FrameResult result;
  result.stats.reference_deferred = true;
  result.stats.corners_left = count_corners(left_, pending_lo_, reference_t_us_);
  track_dense(predict_features(prev_, rect_cam_, predicted_T_cur_prev), reference_t_us_, radius_scale, &result);
  result.stats.circular_matches = static_cast<std::uint32_t>(result.quads.size());
  return result;
}

void StereoFrontend::track_dense(const std::vector<PredictedFeature>& predicted, std::int64_t t_us, double radius_scale,
                                 FrameResult* result) {
  // Loop per previous stereo feature j: L(t-dt) -> L(t) and R(t-dt) -> R(t) by dense search of the
  // current time surfaces around the predictions; L(t) -> R(t) by the stereo matcher from the tracked
  // left position; kept if that stereo partner lands within max_loop_error_px of the tracked R(t).
  DenseWindowOptions window;
  window.radius_px = static_cast<int>(std::ceil(config_.temporal.search_radius_px * radius_scale));
  window.near_radius_px = static_cast<int>(std::ceil(config_.temporal.near_radius_px));
  window.min_zncc = config_.temporal.min_zncc;
  window.subpixel = config_.temporal.subpixel;
  window.method = config_.temporal.subpixel_method;
  window.stride = config_.temporal.search_stride;
  window.lk_max_iterations = config_.temporal.lk_max_iterations;
  window.lk_min_step_px = config_.temporal.lk_min_step_px;
  selector_.clear();  // dedup of the tracked positions (1 px): the first (lowest j) wins
  for (std::size_t j = 0; j < prev_.size(); ++j) {
    if (!predicted[j].valid) continue;
    FeaturePoint f;
    const bool ssd = config_.temporal.score == TemporalScore::Ssd;
    const auto left = match_dense_window(prev_[j].desc_left, predicted[j].left, left_.surface, left_.maps, t_us, window,
                                         &scratch_, &f.desc, ssd ? &prev_[j].raw_left : nullptr, &f.raw);
    if (!left) continue;
    ++result->stats.temporal_matches;
    f.pos = *left;
    f.uc = static_cast<int>(std::lround(left->x()));
    f.vc = static_cast<int>(std::lround(left->y()));
    // The dedup only changes on accept (below), so a position it refuses now is refused at the end.
    if (!selector_.admits(f.pos, /*bucketing=*/false)) continue;
    auto track_right = [&] {
      return match_dense_window(prev_[j].desc_right, predicted[j].right, right_.surface, right_.maps, t_us, window,
                                &scratch_, nullptr, ssd ? &prev_[j].raw_right : nullptr, nullptr);
    };
    auto match_stereo = [&](const DisparityRange& range) {
      return config_.stereo.mode == StereoMode::DenseRow
                 ? match_dense_row(f, 0, right_.surface, right_.maps, t_us, range, config_.stereo, &scratch_)
                 : match_corner_row(f, 0, right_features_, range, config_.stereo);
    };
    std::optional<Vec2> right;
    std::optional<StereoFeature> stereo;
    if (config_.circular.local_disparity_px > 0.0) {
      right = track_right();
      if (!right) continue;
      // The current stereo match is searched near the disparity of the two tracks (the whole row is
      // ambiguous along edges parallel to it); the loop check then bounds its distance to R(t).
      DisparityRange range = disparity_;
      const double d_track = f.pos.x() - right->x();
      range.min_px = std::max(range.min_px, d_track - config_.circular.local_disparity_px);
      range.max_px = std::min(range.max_px, d_track + config_.circular.local_disparity_px);
      if (range.min_px > range.max_px) continue;
      stereo = match_stereo(range);
      if (stereo) ++result->stats.tracked_stereo_matches;
    } else {
      // Independent searches (pure functions of this frame's maps): the stereo match, which fails
      // more often (measured ~20 % against ~3 %), first.
      stereo = match_stereo(disparity_);
      if (!stereo) continue;
      ++result->stats.tracked_stereo_matches;
      right = track_right();
      if (!right) continue;
    }
    if (!stereo || !loop_closes(loop_error_sq(stereo->right, *right), config_.circular)) continue;
    selector_.accept(f.pos);
    const QuadMatch q = quad_of(prev_[j], f.pos, stereo->right, static_cast<std::uint32_t>(j));
    result->quads.push_back(q);
  }
}

template <class Row, class Fn>
void StereoFrontend::for_each_by_row(std::size_t n, Row&& row, Fn&& fn) {
  // The items grouped by integer image row (a counting sort: rows outside the image, or not finite,
  // count as the nearest edge row). Which thread gets an item never changes a result (per-index slots).
  const int rows = std::max(1, left_.surface.rect_size().height_px);
  row_of_.resize(n);
  row_start_.assign(static_cast<std::size_t>(rows) + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = row(i);
    const int v =
        std::isfinite(r) ? static_cast<int>(std::clamp(std::floor(r), 0.0, static_cast<double>(rows - 1))) : 0;
    row_of_[i] = static_cast<std::uint32_t>(v);
    ++row_start_[static_cast<std::size_t>(v) + 1];
  }
  for (std::size_t v = 1; v < row_start_.size(); ++v) row_start_[v] += row_start_[v - 1];
  by_row_.resize(n);
  for (std::size_t i = 0; i < n; ++i) by_row_[row_start_[row_of_[i]]++] = static_cast<std::uint32_t>(i);
  // A few blocks per thread, so that a thread that finishes early takes the next one.
  const std::size_t blocks = std::min(n, static_cast<std::size_t>(4 * pool_->size()));
  pool_->parallel_for(blocks, [&](std::size_t b, int worker) {
    for (std::size_t k = n * b / blocks; k < n * (b + 1) / blocks; ++k) fn(by_row_[k], worker);
  });
}

void StereoFrontend::match_rows_parallel(const std::vector<FeaturePoint>& features, std::int64_t t_us,
                                         std::vector<StereoFeature>* out) {
  stereo_slots_.assign(features.size(), std::nullopt);
  const bool dense = config_.stereo.mode == StereoMode::DenseRow;
  for_each_by_row(
      features.size(), [&](std::size_t i) { return features[i].pos.y(); },
      [&](std::size_t i, int worker) {
        const auto idx = static_cast<std::uint32_t>(i);
        stereo_slots_[i] = dense ? match_dense_row(features[i], idx, right_.surface, right_.maps, t_us, disparity_,
                                                   config_.stereo, &worker_scratch_[static_cast<std::size_t>(worker)])
                                 : match_corner_row(features[i], idx, right_features_, disparity_, config_.stereo);
      });
  out->clear();
  for (const std::optional<StereoFeature>& m : stereo_slots_) {
    if (m) out->push_back(*m);
  }
}

namespace {

DenseWindowOptions dense_window_options(const TemporalMatchConfig& temporal) {
  DenseWindowOptions window;
  window.radius_px = static_cast<int>(std::ceil(temporal.search_radius_px));
  window.near_radius_px = static_cast<int>(std::ceil(temporal.near_radius_px));
  window.min_zncc = temporal.min_zncc;
  window.subpixel = temporal.subpixel;
  window.method = temporal.subpixel_method;
  window.stride = temporal.search_stride;
  window.lk_max_iterations = temporal.lk_max_iterations;
  window.lk_min_step_px = temporal.lk_min_step_px;
  return window;
}

}  // namespace

void StereoFrontend::track_one(std::size_t j, const PredictedFeature& predicted, std::int64_t t_us,
                               DenseRowScratch* scratch, DenseTrack* out) const {
  // The searches of track_dense's loop body for feature j, in the same order and with the same
  // early exits, except the dedup (track_dense_parallel applies it in feature order).
  const DenseWindowOptions window = dense_window_options(config_.temporal);
  const bool ssd = config_.temporal.score == TemporalScore::Ssd;
  *out = DenseTrack{};
  if (!predicted.valid) return;
  FeaturePoint& f = out->f;
  const auto left = match_dense_window(prev_[j].desc_left, predicted.left, left_.surface, left_.maps, t_us, window,
                                       scratch, &f.desc, ssd ? &prev_[j].raw_left : nullptr, &f.raw);
  if (!left) return;
  out->left = true;
  f.pos = *left;
  f.uc = static_cast<int>(std::lround(left->x()));
  f.vc = static_cast<int>(std::lround(left->y()));
  auto track_right = [&] {
    return match_dense_window(prev_[j].desc_right, predicted.right, right_.surface, right_.maps, t_us, window, scratch,
                              nullptr, ssd ? &prev_[j].raw_right : nullptr, nullptr);
  };
  auto match_stereo = [&](const DisparityRange& range) {
    return config_.stereo.mode == StereoMode::DenseRow
               ? match_dense_row(f, 0, right_.surface, right_.maps, t_us, range, config_.stereo, scratch)
               : match_corner_row(f, 0, right_features_, range, config_.stereo);
  };
  if (config_.circular.local_disparity_px > 0.0) {
    out->right = track_right();
    if (!out->right) return;
    DisparityRange range = disparity_;
    const double d_track = f.pos.x() - out->right->x();
    range.min_px = std::max(range.min_px, d_track - config_.circular.local_disparity_px);
    range.max_px = std::min(range.max_px, d_track + config_.circular.local_disparity_px);
    if (range.min_px > range.max_px) {
      out->range_empty = true;
      return;
    }
    out->stereo = match_stereo(range);
  } else {
    out->stereo = match_stereo(disparity_);
    if (!out->stereo) return;
    out->right = track_right();
  }
}

void StereoFrontend::track_dense_parallel(const std::vector<PredictedFeature>& predicted, std::int64_t t_us,
                                          FrameResult* result) {
  // Both surfaces' memos first (concurrently), so that the searches below only read them.
  pool_->parallel_for(2, [&](std::size_t i, int) {
    const Camera& c = i == 0 ? left_ : right_;
    c.surface.prepare_frame(c.maps, t_us);
  });
  tracks_.resize(prev_.size());
  for_each_by_row(
      prev_.size(), [&](std::size_t j) { return predicted[j].left.y(); },
      [&](std::size_t j, int worker) {
        track_one(j, predicted[j], t_us, &worker_scratch_[static_cast<std::size_t>(worker)], &tracks_[j]);
      });
  // track_dense's bookkeeping in feature order: the counts, the dedup (the first, lowest j, wins), the loop.
  const bool local = config_.circular.local_disparity_px > 0.0;
  selector_.clear();
  for (std::size_t j = 0; j < prev_.size(); ++j) {
    const DenseTrack& t = tracks_[j];
    if (!t.left) continue;
    ++result->stats.temporal_matches;
    if (!selector_.admits(t.f.pos, /*bucketing=*/false)) continue;
    if (local) {
      if (!t.right || t.range_empty) continue;
      if (t.stereo) ++result->stats.tracked_stereo_matches;
    } else {
      if (!t.stereo) continue;
      ++result->stats.tracked_stereo_matches;
      if (!t.right) continue;
    }
    if (!t.stereo || !loop_closes(loop_error_sq(t.stereo->right, *t.right), config_.circular)) continue;
    selector_.accept(t.f.pos);
    result->quads.push_back(quad_of(prev_[j], t.f.pos, t.stereo->right, static_cast<std::uint32_t>(j)));
  }
}

}  // namespace esvo::frontend
