#include "esvo/pipeline/odometry.hpp"

#include <algorithm>
#include <limits>
#include <optional>

#include "esvo/common/check.hpp"
#include "esvo/estimation/motion_estimator.hpp"
#include "esvo/frontend/event_activity.hpp"
#include "esvo/frontend/stereo_frontend.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/pipeline/frame_observer.hpp"

namespace esvo::pipeline {

SE3 scale_motion(const SE3& T, std::int64_t dt_from_us, std::int64_t dt_to_us) noexcept {
  if (dt_from_us <= 0) return SE3();
  const double s = static_cast<double>(dt_to_us) / static_cast<double>(dt_from_us);
  return SE3::exp(s * T.log());
}

namespace {

// Median image flow (current minus previous left position) of the inliers; 0 without inliers.
double median_inlier_flow(const std::vector<QuadMatch>& quads, const std::vector<std::uint32_t>& inliers) {
  if (inliers.empty()) return 0.0;
  std::vector<double> flow;
  flow.reserve(inliers.size());
  for (const std::uint32_t i : inliers) flow.push_back((quads[i].cur_left - quads[i].prev_left).norm());
  const auto mid = flow.begin() + static_cast<std::ptrdiff_t>(flow.size() / 2);
  std::nth_element(flow.begin(), mid, flow.end());
  return *mid;
}

// The run's pool: none for one thread (the sequential code path).
std::unique_ptr<ThreadPool> make_pool(int threads) {
  return threads > 1 ? std::make_unique<ThreadPool>(threads) : nullptr;
}

}  // namespace

VisualOdometry::VisualOdometry(const StereoRig& rig, RectificationLut left_lut, RectificationLut right_lut,
                               const frontend::FrontendConfig& frontend_config,
                               const estimation::EstimationConfig& estimation_config,
                               const PipelineConfig& pipeline_config, std::uint64_t seed, StageClock* clock)
    : rig_(rig),
      estimation_config_(estimation_config),
      config_(pipeline_config),
      seed_(seed),
      clock_(clock),
      pool_(make_pool(resolve_thread_count(pipeline_config.threads))),
      frontend_(std::make_unique<frontend::StereoFrontend>(rig, std::move(left_lut), std::move(right_lut),
                                                           frontend_config, pool_.get())) {
  ESVO_CHECK(config_.trigger.events_per_estimate >= 1) << "events_per_estimate must be >= 1";
  ESVO_CHECK(config_.trigger.max_interval_us > 0) << "max_interval_us must be > 0";
}

VisualOdometry::~VisualOdometry() = default;

std::int64_t VisualOdometry::clock_now() const { return clock_ != nullptr ? clock_->now_ns() : 0; }

void VisualOdometry::feed(const StereoEventChunk& chunk, std::int64_t until_us) {
  const std::int64_t t0 = clock_now();
  const auto end_of = [until_us](const EventChunk& c, std::size_t from) {
    const auto it = std::lower_bound(c.t_us.begin() + static_cast<std::ptrdiff_t>(from), c.t_us.end(), until_us);
    return static_cast<std::size_t>(it - c.t_us.begin());
  };
  const std::size_t left_end = end_of(chunk.left, left_pos_);
  const std::size_t right_end = end_of(chunk.right, right_pos_);
  frontend_->process_both(chunk.left, left_pos_, left_end, chunk.right, right_pos_, right_end);
  left_since_estimate_ += left_end - left_pos_;
  events_left_ += left_end - left_pos_;
  events_right_ += right_end - right_pos_;
  left_pos_ = left_end;
  right_pos_ = right_end;
  stage_ns_[static_cast<std::size_t>(Stage::EventMapsArcStar)] += clock_now() - t0;
}

void VisualOdometry::process(const StereoEventChunk& chunk, std::vector<EstimateRecord>* out) {
  left_pos_ = 0;
  right_pos_ = 0;
  if (!stream_started_) {
    stream_started_ = true;
    last_estimate_us_ = chunk.window.begin_us;
  }
  const auto n_per_estimate = static_cast<std::uint64_t>(config_.trigger.events_per_estimate);
  const EventChunk& left = chunk.left;
  for (;;) {
    std::int64_t t_count = std::numeric_limits<std::int64_t>::max();
    const std::uint64_t need = n_per_estimate > left_since_estimate_ ? n_per_estimate - left_since_estimate_ : 1;
    if (left_pos_ + need - 1 < left.size()) t_count = left.t_us[left_pos_ + need - 1] + 1;
    const bool flow_capped = flow_interval_us_ > 0 && flow_interval_us_ < config_.trigger.max_interval_us;
    const std::int64_t t_deadline =
        last_estimate_us_ + (flow_capped ? flow_interval_us_ : config_.trigger.max_interval_us);
    if (t_deadline < t_count && t_deadline <= chunk.window.end_us) {
      feed(chunk, t_deadline);
      trigger(t_deadline, flow_capped ? Trigger::Flow : Trigger::Interval, out);
    } else if (t_count != std::numeric_limits<std::int64_t>::max()) {
      feed(chunk, t_count);
      trigger(t_count, Trigger::Count, out);
    } else {
      feed(chunk, chunk.window.end_us);
      break;
    }
  }
}

void VisualOdometry::finish(std::int64_t end_us, std::vector<EstimateRecord>* out) {
  if (anchored_ && end_us > last_estimate_us_ &&
      left_since_estimate_ >= static_cast<std::uint64_t>(std::max(1, config_.trigger.min_events))) {
    trigger(end_us, Trigger::End, out);
  }
  // Nothing after the stream can measure across a gap still open: a short one goes on at the velocity
  // measured before it (none if the frame before it was not measured); a longer one is lost.
  if (!gap_.empty()) extrapolate_gap(out);
}

// One estimate at t_us: match, anchor or estimate, keyframe decision, Arc* schedule.
void VisualOdometry::trigger(std::int64_t t_us, Trigger why, std::vector<EstimateRecord>* out) {
  const std::uint64_t n_events = left_since_estimate_;
  const bool quiet = why == Trigger::Interval && n_events < static_cast<std::uint64_t>(config_.trigger.min_events);
  if (quiet && !anchored_) {
    // Nothing to anchor the world on yet: wait for more events.
    last_estimate_us_ = t_us;
    return;
  }
  left_since_estimate_ = 0;
  const std::int64_t dt_us = t_us - last_estimate_us_;
  interval_begin_us_ = last_estimate_us_;
  last_estimate_us_ = t_us;

  EstimateRecord rec;
  rec.t_us = t_us;
  rec.left_events = static_cast<std::uint32_t>(std::min<std::uint64_t>(n_events, 0xffffffffU));
  // Constant-velocity prediction of this frame relative to the previous one and to the reference.
  const SE3 step_prior = has_motion_ ? scale_motion(last_T_cur_prev_, last_motion_dt_us_, dt_us) : SE3();
  const SE3 prior = step_prior * T_last_ref_;
  if (observer_ != nullptr) begin_observation();
  const frontend::FrameResult frame = match(t_us, prior, &rec);
  const bool first = !anchored_;
  if (first && !anchor()) return;

  const int steps_since_ref = frames_since_ref_ + 1;  // intervals between the reference and this frame
  const std::int64_t ref_t_us = ref_t_us_;
  if (quiet && !gap_.empty()) {
    // A quiet interval ends a gap (nothing measures across it).
    T_world_rect_ = end_gap_at_quiet(t_us, out);
  }
  // The first frame anchors the world; a quiet interval holds the pose. Neither attempts a motion.
  const StepOutcome step = first || quiet ? hold(&rec) : estimate(frame, prior, step_prior, dt_us, &rec);
  // A failure after enough events, too few of them the scene's (a hover in sensor noise): should it stay
  // unmeasured (it is still bridged), no motion was lost (Recovery::Quiet), and a gap with it is not
  // filled with motion. Whatever the trigger: in a failure run the flow cap keeps the interval of the
  // last measured motion, so a hover entered in one is cut into short flow-triggered intervals; their
  // scene events are counted per max_interval_us, as a max-interval estimate's are. Only failures
  // need the noise estimate, made here while the maps are still at t_us.
  rec.noise_only = rec.kind == EstimateKind::Failed &&
                   config_.trigger.noise_only(scene_events(n_events, interval_begin_us_, t_us), dt_us);
  decide_reference(step, &rec);
  lap(Stage::Pose);
  count_stereo_matches(frame, &rec);
  schedule_left_corners(rec, step.median_flow, steps_since_ref);
  schedule_flow_cap(rec, step.median_flow, ref_t_us);
  ++estimate_index_;
  rec.T_world_rect = T_world_rect_;
  last_measured_ = rec.kind == EstimateKind::Ok;
  if (snapshot_) end_observation(recovered_frame_ ? *recovered_frame_ : frame, prior, rec);
  recovered_frame_.reset();
  emit(std::move(rec), out);
}

double VisualOdometry::scene_events(std::uint64_t n_events, std::int64_t interval_begin_us, std::int64_t t_us) const {
  const auto n = static_cast<double>(n_events);
  if (!config_.trigger.discount_noise) return n;
  // Noise pixels of the interval's last kNoiseWindowUs, scaled to the whole interval (a noise pixel
  // fires about once per window; a hot pixel's events over the interval scale the same way).
  const std::int64_t begin_us = std::max(interval_begin_us, t_us - frontend::kNoiseWindowUs);
  if (begin_us >= t_us) return n;
  const frontend::PixelActivity a = frontend::pixel_activity(frontend_->maps(CameraId::Left), begin_us, t_us);
  const double scale = static_cast<double>(t_us - interval_begin_us) / static_cast<double>(t_us - begin_us);
  return n - scale * a.noise_pixels();
}

void VisualOdometry::emit(EstimateRecord rec, std::vector<EstimateRecord>* out) {
  // fail() marks a failed frame that becomes the reference as interpolated; one that could not
  // (no corners, decide_reference) kept the old reference after all.
  if (rec.recovery == Recovery::Interpolated && !rec.reference) rec.recovery = Recovery::Bridged;
  if (rec.noise_only && gap_has(/*noise_only=*/false)) {
    // A failure on sensor noise ends a gap of the scene's failures; itself quiet.
    const SE3 T_world_end = end_gap_at_quiet(rec.t_us, out);
    rec.T_world_rect = T_world_end;
    T_world_rect_ = T_world_end;
    if (rec.reference) T_world_ref_ = T_world_end;
    rec.recovery = Recovery::Quiet;
    ++recovery_counts_[static_cast<std::size_t>(rec.recovery)];
    out->push_back(std::move(rec));
    return;
  }
  if (rec.kind == EstimateKind::Failed && !rec.noise_only && !gap_.empty() && !gap_has(/*noise_only=*/false)) {
    // A failure of the scene's after failures on sensor noise: those stay quiet (held), and a new gap
    // begins at the last of them, from rest. One gap never holds both, so a hover's quiet intervals do
    // not make the failures after them lost, nor are they filled with the motion after them.
    const std::int64_t quiet_end_us = gap_.back().t_us;
    give_up_gap(out);
    gap_begin_us_ = quiet_end_us;
    gap_rate_before_ = Vec6::Zero();
  }
  if (rec.recovery == Recovery::Interpolated) {
    // The velocities on both sides stand for the gap only if it is short and none of its intervals
    // was sensor noise (a hover, which they would fill with motion). A gap is failures on sensor
    // noise only or of the scene's only (the two cases above), so the frame itself decides.
    if (rec.noise_only || gap_.size() + 1 > static_cast<std::size_t>(std::max(1, config_.recovery.max_fill_frames))) {
      rec.recovery = Recovery::Lost;
    }
  }
  const bool waits = rec.recovery == Recovery::Bridged || rec.recovery == Recovery::Interpolated;
  if (!gap_.empty()) {
    if (rec.kind == EstimateKind::Ok) {
      close_gap(rec, out);
    } else if (!waits) {
      give_up_gap(out);
    }
  }
  if (waits) {
    // A failed frame waits for a measured frame. fail() has set the gap's beginning.
    if (rec.recovery == Recovery::Interpolated) {
      gap_kind_ = GapKind::ByVelocity;
      fill_ref_ = gap_.size();
    } else if (gap_kind_ == GapKind::None) {
      gap_kind_ = GapKind::KeptReference;
    }
    gap_.push_back(std::move(rec));
    return;
  }
  if (rec.recovery == Recovery::Lost && rec.noise_only) rec.recovery = Recovery::Quiet;
  ++recovery_counts_[static_cast<std::size_t>(rec.recovery)];
  out->push_back(std::move(rec));
}

void VisualOdometry::close_gap(const EstimateRecord& measured, std::vector<EstimateRecord>* out) {
  // Poses on the SE3 geodesic from T_a (at t_a) to T_b (at t_b), at time t.
  const auto geodesic = [](const SE3& T_a, std::int64_t t_a, const SE3& T_b, std::int64_t t_b) {
    const Vec6 xi = (T_a.inverse() * T_b).log();
    const auto span = static_cast<double>(t_b - t_a);
    return [=](std::int64_t t) { return T_a * SE3::exp(static_cast<double>(t - t_a) / span * xi); };
  };
  // The anchor: the last pose known when the frame was measured against its reference. Kept
  // reference: the pose before the gap, and every frame of the gap was measured across. By velocity:
  // the reference gap_[fill_ref_], placed by close_gap_by_velocity(); the frames up to it lie between
  // the gap's beginning and it (interpolated), those kept against it were measured across.
  const bool by_velocity = gap_kind_ == GapKind::ByVelocity;
  const std::size_t first_kept = by_velocity ? fill_ref_ + 1 : 0;
  const SE3 T_world_anchor = by_velocity ? gap_[fill_ref_].T_world_rect : T_world_gap_begin_;
  const std::int64_t anchor_us = by_velocity ? gap_[fill_ref_].t_us : gap_begin_us_;
  const auto before = geodesic(T_world_gap_begin_, gap_begin_us_, T_world_anchor, anchor_us);
  const auto after = geodesic(T_world_anchor, anchor_us, measured.T_world_rect, measured.t_us);
  for (std::size_t i = 0; i < gap_.size(); ++i) {
    EstimateRecord& g = gap_[i];
    if (i + 1 < first_kept) {
      place(g, before(g.t_us), Recovery::Interpolated, out);
    } else if (i + 1 == first_kept) {
      place(g, T_world_anchor, Recovery::Interpolated, out);
    } else {
      place(g, after(g.t_us), Recovery::Bridged, out);
    }
  }
  if (gap_.size() > first_kept) {
    // The motion prior: the mean motion measured across the frames kept against the reference.
    last_T_cur_prev_ = (T_world_anchor.inverse() * measured.T_world_rect).inverse();
    last_motion_dt_us_ = measured.t_us - anchor_us;
  }
  clear_gap();
}

void VisualOdometry::close_gap_by_velocity(const SE3& T_cur_ref) {
  EstimateRecord& g = gap_[fill_ref_];
  const Vec6 rate_after =
      T_cur_ref.inverse().log() / static_cast<double>(std::max<std::int64_t>(last_estimate_us_ - g.t_us, 1));
  const Vec6 rate_before = gap_rate_before_;
  const auto dt_gap = static_cast<double>(g.t_us - gap_begin_us_);
  g.T_world_rect = T_world_gap_begin_ * SE3::exp(0.5 * dt_gap * (rate_before + rate_after));
  T_world_ref_ = g.T_world_rect;
}

bool VisualOdometry::gap_has(bool noise_only) const {
  return std::any_of(gap_.begin(), gap_.end(), [&](const EstimateRecord& g) { return g.noise_only == noise_only; });
}

Vec6 VisualOdometry::gap_start_rate() const {
  // A gap with a quiet interval began in a hover: it starts from none.
  return gap_has(/*noise_only=*/true) ? Vec6(Vec6::Zero()) : gap_rate_before_;
}

SE3 VisualOdometry::end_gap_at_quiet(std::int64_t end_us, std::vector<EstimateRecord>* out) {
  if (!gap_has(/*noise_only=*/false) ||
      gap_.size() > static_cast<std::size_t>(std::max(1, config_.recovery.max_fill_frames))) {
    give_up_gap(out);
    return T_world_gap_begin_;
  }
  // From the velocity before the gap down to none at end_us, at a constant rate. The quiet interval is
  // the measurement after the gap: its scene events say the image stood still.
  const Vec6 rate = gap_start_rate();
  const auto span = static_cast<double>(std::max<std::int64_t>(end_us - gap_begin_us_, 1));
  const auto pose_at = [&](std::int64_t t) {
    const auto tau = static_cast<double>(t - gap_begin_us_);
    return T_world_gap_begin_ * SE3::exp((tau - 0.5 * tau * tau / span) * rate);
  };
  for (EstimateRecord& g : gap_)
    place(g, pose_at(g.t_us), g.noise_only ? Recovery::Quiet : Recovery::Interpolated, out);
  clear_gap();
  return pose_at(end_us);
}

void VisualOdometry::extrapolate_gap(std::vector<EstimateRecord>* out) {
  if (!gap_has(/*noise_only=*/false) ||
      gap_.size() > static_cast<std::size_t>(std::max(1, config_.recovery.max_bridge_frames))) {
    T_world_rect_ = T_world_gap_begin_;
    give_up_gap(out);
    return;
  }
  const Vec6 rate = gap_start_rate();
  for (EstimateRecord& g : gap_) {
    T_world_rect_ = T_world_gap_begin_ * SE3::exp(static_cast<double>(g.t_us - gap_begin_us_) * rate);
    place(g, T_world_rect_, g.noise_only ? Recovery::Quiet : Recovery::Extrapolated, out);
  }
  clear_gap();
}

void VisualOdometry::give_up_gap(std::vector<EstimateRecord>* out) {
  // The pose is held over a lost gap: extrapolating the last motion through a run of failures drifts
  // without bound (a hover whose noise events make failed estimates: 64 cm on a simulated flight).
  for (EstimateRecord& g : gap_) place(g, T_world_gap_begin_, g.noise_only ? Recovery::Quiet : Recovery::Lost, out);
  clear_gap();
}

void VisualOdometry::place(EstimateRecord& g, const SE3& T_world_rect, Recovery recovery,
                           std::vector<EstimateRecord>* out) {
  g.T_world_rect = T_world_rect;
  g.recovery = recovery;
  ++recovery_counts_[static_cast<std::size_t>(recovery)];
  out->push_back(std::move(g));
}

void VisualOdometry::lap(Stage stage) {
  const std::int64_t now = clock_now();
  stage_ns_[static_cast<std::size_t>(stage)] += now - lap_ns_;
  lap_ns_ = now;
}

frontend::FrameResult VisualOdometry::match(std::int64_t t_us, const SE3& prior, EstimateRecord* rec) {
  lap_ns_ = clock_now();
  frontend::FrameResult frame = frontend_->make_frame(t_us, &prior);
  lap(Stage::Matching);
  rec->corners_left = frame.stats.corners_left;
  rec->corners_right = frame.stats.corners_right;
  rec->temporal_matches = frame.stats.temporal_matches;
  rec->circular_matches = frame.stats.circular_matches;
  return frame;
}

bool VisualOdometry::anchor() {
  // The world is anchored at the first frame with enough stereo features to be the first reference
  // (the event maps are still filling); before it there is no world and no estimate: the frontend
  // keeps such a frame only until the next one replaces it.
  const std::uint32_t reference_stereo = frontend_->finish_reference();
  lap(Stage::Matching);
  if (reference_stereo < static_cast<std::uint32_t>(config_.anchor_min_stereo)) {
    ++frames_before_anchor_;
    return false;
  }
  anchored_ = true;
  return true;
}

VisualOdometry::StepOutcome VisualOdometry::hold(EstimateRecord* rec) {
  has_motion_ = false;
  rec->kind = EstimateKind::Held;
  rec->status = "held";
  return {true, T_last_ref_, 0.0};
}

VisualOdometry::StepOutcome VisualOdometry::estimate(const frontend::FrameResult& frame, const SE3& prior,
                                                     const SE3& step_prior, std::int64_t dt_us, EstimateRecord* rec) {
  Rng rng = Rng::derive(seed_, "ransac", estimate_index_);
  const estimation::MotionEstimate me = estimation::estimate_motion(frame.quads, RectifiedStereoCamera::from_rig(rig_),
                                                                    estimation_config_, rng, prior, pool_.get());
  rec->ransac_hypotheses = me.ransac.hypotheses;
  rec->inliers = static_cast<std::uint32_t>(me.inlier_indices.size());
  rec->samples = me.ransac.chosen_samples;
  rec->rmse_px = me.rmse_px;
  rec->gn_iterations = me.gn_iterations;
  if (snapshot_) observe_motion(me);
  if (me.ok()) return accept(frame, me, dt_us, rec);
  if (std::optional<StepOutcome> recovered = recover(prior, dt_us, rec)) return *recovered;
  return fail(me, prior, step_prior, rec);
}

std::optional<VisualOdometry::StepOutcome> VisualOdometry::recover(const SE3& prior, std::int64_t dt_us,
                                                                   EstimateRecord* rec) {
  const RecoveryConfig& rc = config_.recovery;
  if (!rc.enabled) return std::nullopt;
  const std::optional<frontend::FrameResult> frame = frontend_->retrack(&prior, rc.search_radius_scale);
  if (!frame) return std::nullopt;
  estimation::EstimationConfig ec = estimation_config_;
  ec.ransac.inlier_threshold_px = std::max(ec.ransac.inlier_threshold_px, rc.inlier_threshold_px);
  ec.ransac.min_inliers = std::min(ec.ransac.min_inliers, rc.min_inliers);
  Rng rng = Rng::derive(seed_, "ransac_recovery", estimate_index_);
  const estimation::MotionEstimate me =
      estimation::estimate_motion(frame->quads, RectifiedStereoCamera::from_rig(rig_), ec, rng, prior, pool_.get());
  if (!me.ok()) return std::nullopt;
  rec->temporal_matches = frame->stats.temporal_matches;
  rec->circular_matches = frame->stats.circular_matches;
  rec->ransac_hypotheses = me.ransac.hypotheses;
  rec->inliers = static_cast<std::uint32_t>(me.inlier_indices.size());
  rec->samples = me.ransac.chosen_samples;
  rec->rmse_px = me.rmse_px;
  rec->gn_iterations = me.gn_iterations;
  rec->recovery = Recovery::Recovered;
  if (!snapshot_) return accept(*frame, me, dt_us, rec);
  observe_motion(me);
  recovered_frame_ = std::make_unique<frontend::FrameResult>(*frame);  // what the observer is shown
  return accept(*recovered_frame_, me, dt_us, rec);
}

VisualOdometry::StepOutcome VisualOdometry::accept(const frontend::FrameResult& frame,
                                                   const estimation::MotionEstimate& me, std::int64_t dt_us,
                                                   EstimateRecord* rec) {
  const KeyframeConfig& kf = config_.keyframe;
  StepOutcome step;
  step.median_flow = median_inlier_flow(frame.quads, me.inlier_indices);
  // Standing still (hover): no measurable image motion since the reference -> exactly none.
  const SE3 T_cur_ref = step.median_flow < kf.still_flow_px ? SE3() : me.T_cur_prev;
  if (gap_kind_ == GapKind::ByVelocity) close_gap_by_velocity(T_cur_ref);
  T_world_rect_ = T_world_ref_ * T_cur_ref.inverse();
  last_T_cur_prev_ = T_cur_ref * T_last_ref_.inverse();
  last_motion_dt_us_ = dt_us;
  has_motion_ = true;
  rec->kind = EstimateKind::Ok;
  rec->status = "ok";
  // The reference stays while the image moved too little since it (and it is young, well matched).
  step.promote =
      !(kf.min_flow_px > 0.0 && frames_since_ref_ + 1 < kf.max_frames &&
        me.inlier_indices.size() >= static_cast<std::size_t>(kf.min_inliers) && step.median_flow < kf.min_flow_px);
  step.T_cur_ref_kept = T_cur_ref;
  return step;
}

VisualOdometry::StepOutcome VisualOdometry::fail(const estimation::MotionEstimate& me, const SE3& prior,
                                                 const SE3& step_prior, EstimateRecord* rec) {
  const KeyframeConfig& kf = config_.keyframe;
  rec->kind = EstimateKind::Failed;
  rec->status = "failed:" + std::string(estimation::status_name(me.status));
  rec->recovery = Recovery::Lost;
  if (config_.failure_policy == FailurePolicy::Bridge) {
    StepOutcome step;
    step.T_cur_ref_kept = prior;
    // The reference stays, so that the next estimate against it measures across this interval
    // (emit() then interpolates this frame's pose) ...
    const RecoveryConfig& rc = config_.recovery;
    if (gap_kind_ == GapKind::None) {
      // A new gap begins after the previous frame.
      T_world_gap_begin_ = T_world_rect_;
      gap_begin_us_ = interval_begin_us_;
      gap_rate_before_ = last_measured_ && last_motion_dt_us_ > 0
                             ? Vec6(last_T_cur_prev_.inverse().log() / static_cast<double>(last_motion_dt_us_))
                             : Vec6(Vec6::Zero());
    }
    // A reference made in a quiet interval (a hover: from a few hundred events) is the likely cause of
    // the failure, as is one with few stereo features.
    const bool good_reference =
        !reference_held_ && reference_stereo_ >= static_cast<std::uint32_t>(config_.keyframe.min_kept_stereo);
    if (frontend_->can_retain_reference() && good_reference &&
        kept_in_gap() + 1 < static_cast<std::size_t>(std::max(1, rc.max_bridge_frames))) {
      rec->recovery = Recovery::Bridged;
      step.promote = false;
      return step;
    }
    // ... else this frame becomes the reference, its pose held for now: once a later frame is measured
    // against it, the gap's motion up to it is interpolated by velocity (emit(), within max_fill_frames;
    // else the gap is lost, held).
    T_world_rect_ = T_world_gap_begin_;
    rec->recovery = Recovery::Interpolated;
    return step;
  }
  if (config_.failure_policy == FailurePolicy::ConstantVelocity && has_motion_) {
    T_world_rect_ = T_world_rect_ * step_prior.inverse();
  }
  // Keyframe tracking: keep the reference, so that the next frame's estimate against it still
  // covers this interval (a failure then loses no motion); predicted at constant velocity.
  StepOutcome step;
  step.T_cur_ref_kept = prior;
  step.promote = !(kf.retain_on_failure && kf.min_flow_px > 0.0 && frames_since_ref_ + 1 < kf.max_frames);
  return step;
}

void VisualOdometry::decide_reference(const StepOutcome& step, EstimateRecord* rec) {
  bool promote = step.promote;
  // A frame after an interval without corner detection has no features to be a reference with.
  if (!left_corners_on_) {
    ++frames_without_corners_;
    if (promote) ++late_references_;
    promote = false;
  }
  if (!promote) T_last_ref_ = step.T_cur_ref_kept;
  if (!promote && frontend_->retain_reference()) {
    ++frames_since_ref_;
    rec->reference = false;
  } else {
    T_world_ref_ = T_world_rect_;
    T_last_ref_ = SE3();
    frames_since_ref_ = 0;
    ref_t_us_ = rec->t_us;
    reference_held_ = rec->kind == EstimateKind::Held;
    rec->reference = true;
  }
}

void VisualOdometry::count_stereo_matches(const frontend::FrameResult& frame, EstimateRecord* rec) {
  // A new reference: its stereo features (matched now if deferred); a frame that only tracked: the
  // stereo matches it made (its tracked features' with deferred matching, else its own features').
  const std::uint32_t reference_stereo = frontend_->finish_reference();
  if (rec->reference) reference_stereo_ = reference_stereo;
  rec->stereo_matches = rec->reference ? reference_stereo
                                       : (frame.stats.reference_deferred ? frame.stats.tracked_stereo_matches
                                                                         : frame.stats.stereo_matches);
  lap(Stage::Matching);
}

void VisualOdometry::schedule_flow_cap(const EstimateRecord& rec, double median_flow, std::int64_t ref_t_us) {
  const TriggerConfig& tc = config_.trigger;
  if (rec.kind == EstimateKind::Failed) {
    // A failure keeps the interval (the motion that made it fail is likely still there), or shortens it.
    if (!rec.noise_only && tc.failure_interval_scale < 1.0) {
      const std::int64_t current = flow_interval_us_ > 0 ? flow_interval_us_ : tc.max_interval_us;
      flow_interval_us_ = std::max(tc.min_interval_us,
                                   static_cast<std::int64_t>(static_cast<double>(current) * tc.failure_interval_scale));
    }
    return;
  }
  if (tc.max_flow_px <= 0.0) {
    flow_interval_us_ = 0;  // max_interval_us
    return;
  }
  if (rec.kind == EstimateKind::Held) {
    flow_interval_us_ = 0;  // no motion known: max_interval_us
  } else if (rec.kind == EstimateKind::Ok && rec.t_us > ref_t_us) {
    const double px_per_us = median_flow / static_cast<double>(rec.t_us - ref_t_us);
    const double interval = px_per_us > 0.0 ? tc.max_flow_px / px_per_us : static_cast<double>(tc.max_interval_us);
    flow_interval_us_ =
        std::clamp(static_cast<std::int64_t>(std::min(interval, 1e15)), tc.min_interval_us, tc.max_interval_us);
  }
}

void VisualOdometry::schedule_left_corners(const EstimateRecord& rec, double median_flow, int steps_since_ref) {
  const KeyframeConfig& kf = config_.keyframe;
  if (!(kf.corner_ahead_ratio > 0.0 && frontend_->defers_references())) return;
  // Corners through the next interval only if its frame may become the reference.
  const double r = kf.corner_ahead_ratio;
  bool detect = true;
  if (rec.kind == EstimateKind::Ok && kf.min_flow_px > 0.0) {
    const int next_steps = rec.reference ? 1 : frames_since_ref_ + 1;
    const double predicted_flow = median_flow / steps_since_ref * next_steps;
    detect = predicted_flow >= r * kf.min_flow_px || static_cast<double>(rec.inliers) * r < kf.min_inliers ||
             frames_since_ref_ + 1 >= kf.max_frames;
  }
  left_corners_on_ = detect;
  frontend_->set_left_corner_detection(detect);
}

}  // namespace esvo::pipeline
