#pragma once
// VisualOdometry: the deterministic core. Events in, poses out, driven by event timestamps only
// (no threads, no wall clock: stage timing, when wanted, goes through an injected StageClock).
//
// Per estimate (README "Method"): the frontend turns the events since the previous estimate into stereo +
// temporal + circular feature quads; 3-point RANSAC + Gauss-Newton gives T_cur_prev in the rectified
// left frame; the pose integrates as T_world_cam(t) = T_world_cam(t - dt) · T_prev_cur.
//
// Trigger (adaptive rate): an estimate after every N left events (`events_per_estimate`); also at
// t_last + max_interval_us when at least `min_events` new left events arrived; with fewer (a quiet
// scene, hover) the pose is held and the step is reported as `held` (a failure whose events are
// mostly sensor noise is `quiet`: trigger.discount_noise); and, with trigger.max_flow_px,
// once the image is predicted to have moved that far. A failed estimate is reported
// as `failed:<reason>` after a recovery attempt, the pose following `failure_policy` (bridge: the records
// of failed frames are appended only once a later frame resolves them, interpolated, or the gap is
// given up as lost; at most recovery.max_fill_frames + max_bridge_frames records wait). There is no
// initialisation and no reset: the first trigger anchors the world frame (rectified left camera at
// that time, status `held`).
//
// Chunk independence: each camera's event maps are independent and a trigger at time t processes
// exactly the events with timestamp < t of both cameras, so the results do not depend on how the
// reader cut the stream into chunks.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/common/thread_pool.hpp"
#include "esvo/common/types.hpp"
#include "esvo/estimation/estimation_config.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_rig.hpp"
#include "esvo/pipeline/pipeline_config.hpp"

namespace esvo::frontend {
class StereoFrontend;
struct FrameResult;
}  // namespace esvo::frontend
namespace esvo::estimation {
struct MotionEstimate;
}  // namespace esvo::estimation

namespace esvo::pipeline {

class FrameObserver;
struct FrameSnapshot;

enum class Stage { EventMapsArcStar = 0, Matching = 1, Pose = 2 };
inline constexpr std::size_t kNumStages = 3;

// Optional monotonic clock for per-stage timing, supplied by the run layer; never affects results.
class StageClock {
 public:
  virtual ~StageClock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() = 0;
};

enum class EstimateKind { Ok, Held, Failed };

// How the interval ending at an estimate got its motion (README "Failures"):
//   none: measured at the first attempt (or held);
//   recovered: measured at the recovery attempt (wider search and inlier gate);
//   bridged: not measured, but a later frame was measured against the same reference across it: the
//            pose is interpolated between the measured poses on both sides;
//   interpolated: not measured, nor measured across: the gap's reference changed (max_bridge_frames,
//            or a reference too poor to keep), and its motion up to the new reference is the mean of
//            the velocities measured before the gap and after the new reference (max_fill_frames);
//            also a gap that a quiet interval ends: its motion slows from the velocity before it to none;
//   extrapolated: not measured, in a gap still open when the stream ends (at most max_bridge_frames):
//            moved on at the velocity measured before the gap;
//   lost: not measured; the pose is held (bridge) or follows failure_policy;
//   quiet: not measured either, but the interval's left events were too few once the sensor noise is
//          discounted (trigger.discount_noise; a hover in background noise): as after a quiet
//          interval, no motion is taken to be lost.
enum class Recovery { None, Recovered, Bridged, Interpolated, Extrapolated, Lost, Quiet };
inline constexpr std::size_t kNumRecoveries = 7;
inline constexpr config::EnumNames<Recovery, kNumRecoveries> kRecoveryNames{{{"none", Recovery::None},
                                                                             {"recovered", Recovery::Recovered},
                                                                             {"bridged", Recovery::Bridged},
                                                                             {"interpolated", Recovery::Interpolated},
                                                                             {"extrapolated", Recovery::Extrapolated},
                                                                             {"lost", Recovery::Lost},
                                                                             {"quiet", Recovery::Quiet}}};

struct EstimateRecord {
  std::int64_t t_us = 0;
  EstimateKind kind = EstimateKind::Held;
  std::string status;  // "ok", "held", "failed:<reason>"
  Recovery recovery = Recovery::None;
  // A failed estimate whose left events are mostly sensor noise (trigger.discount_noise): should it stay
  // unmeasured, its recovery is quiet, not lost, and no gap with it is interpolated. Not written to
  // estimates.jsonl.
  bool noise_only = false;
  bool reference = false;         // this frame is the reference of the next estimates
  std::uint32_t left_events = 0;  // left events since the previous estimate
  std::uint32_t corners_left = 0;
  std::uint32_t corners_right = 0;  // 0 with stereo.mode dense_row (no right Arc*, FrameStats)
  // A reference frame: the stereo matches of its own left features; a frame that only tracked the
  // reference (keyframe tracking): those it made (FrameStats: tracked, or its own when not deferred).
  std::uint32_t stereo_matches = 0;
  std::uint32_t temporal_matches = 0;
  std::uint32_t circular_matches = 0;
  std::uint32_t ransac_hypotheses = 0;
  std::uint32_t inliers = 0;
  std::vector<std::array<std::uint32_t, 3>> samples;  // RANSAC samples of the chosen hypothesis
  double rmse_px = 0.0;
  std::uint32_t gn_iterations = 0;
  SE3 T_world_rect;  // pose of the RECTIFIED left camera
};

class VisualOdometry {
 public:
  // `left_lut` / `right_lut`: raw <-> rectified tables of the two cameras.
  VisualOdometry(const StereoRig& rig, RectificationLut left_lut, RectificationLut right_lut,
                 const frontend::FrontendConfig& frontend_config, const estimation::EstimationConfig& estimation_config,
                 const PipelineConfig& pipeline_config, std::uint64_t seed, StageClock* clock = nullptr);
  ~VisualOdometry();
  VisualOdometry(const VisualOdometry&) = delete;
  VisualOdometry& operator=(const VisualOdometry&) = delete;

  // Consumes one chunk (chunks must be consecutive); appends every estimate made to `out`.
  void process(const StereoEventChunk& chunk, std::vector<EstimateRecord>* out);
  // Ends the stream at `end_us`: a last estimate if enough left events arrived since the previous.
  void finish(std::int64_t end_us, std::vector<EstimateRecord>* out);

  // Accumulated wall time per stage (0 without a clock) and events processed per camera.
  [[nodiscard]] const std::array<std::int64_t, kNumStages>& stage_ns() const noexcept { return stage_ns_; }
  [[nodiscard]] std::uint64_t events_processed() const noexcept { return events_left_ + events_right_; }
  [[nodiscard]] std::uint64_t events_left() const noexcept { return events_left_; }
  [[nodiscard]] std::uint64_t events_right() const noexcept { return events_right_; }
  // Frames built before the world was anchored (fewer than anchor_min_stereo stereo matches).
  [[nodiscard]] std::uint64_t frames_before_anchor() const noexcept { return frames_before_anchor_; }
  // keyframe.corner_ahead_ratio: frames made after an interval without left Arc* (no features), and
  // those of them that would have become the reference (they kept the old one instead).
  [[nodiscard]] std::uint64_t frames_without_corners() const noexcept { return frames_without_corners_; }
  [[nodiscard]] std::uint64_t late_references() const noexcept { return late_references_; }
  // Intervals by Recovery (indexed by the enum; none counts every other estimate).
  [[nodiscard]] const std::array<std::uint64_t, kNumRecoveries>& recovery_counts() const noexcept {
    return recovery_counts_;
  }

  // Optional look at chosen estimates (frame_observer.hpp); nullptr (the default): none. Not owned.
  void set_frame_observer(FrameObserver* observer) noexcept { observer_ = observer; }

 private:
  enum class Trigger { Count, Interval, Flow, End };
  // What the motion step leaves for the keyframe decision.
  struct StepOutcome {
    bool promote = true;       // this frame becomes the next reference (unless it has no corners)
    SE3 T_cur_ref_kept;        // this frame relative to the reference, should the reference be kept
    double median_flow = 0.0;  // median inlier image flow since the reference [px]
  };

  void feed(const StereoEventChunk& chunk, std::int64_t until_us);
  void trigger(std::int64_t t_us, Trigger why, std::vector<EstimateRecord>* out);
  // The left events of the interval [interval_begin_us, t_us) that come from the scene: all of them, or
  // with trigger.discount_noise those the noise estimate of the left event maps leaves
  // (event_activity.hpp). The maps must be at t_us.
  [[nodiscard]] double scene_events(std::uint64_t n_events, std::int64_t interval_begin_us, std::int64_t t_us) const;
  // The steps of one estimate, in order.
  // Builds the frame (features, stereo, temporal and circular matches) predicted at `prior`.
  [[nodiscard]] frontend::FrameResult match(std::int64_t t_us, const SE3& prior, EstimateRecord* rec);
  // Before the world exists: anchors it at this frame if it has anchor_min_stereo stereo matches.
  [[nodiscard]] bool anchor();
  // No motion is attempted (the anchor frame, a quiet interval): the pose is held.
  [[nodiscard]] StepOutcome hold(EstimateRecord* rec);
  // RANSAC + Gauss-Newton against the reference, then accept() or fail().
  [[nodiscard]] StepOutcome estimate(const frontend::FrameResult& frame, const SE3& prior, const SE3& step_prior,
                                     std::int64_t dt_us, EstimateRecord* rec);
  // A motion was found: the pose follows it (none when standing still); keep the reference or not.
  [[nodiscard]] StepOutcome accept(const frontend::FrameResult& frame, const estimation::MotionEstimate& me,
                                   std::int64_t dt_us, EstimateRecord* rec);
  // The recovery attempt of a failed estimate; nullopt when off or not possible.
  [[nodiscard]] std::optional<StepOutcome> recover(const SE3& prior, std::int64_t dt_us, EstimateRecord* rec);
  // No motion: the pose follows failure_policy; the reference may be retained.
  [[nodiscard]] StepOutcome fail(const estimation::MotionEstimate& me, const SE3& prior, const SE3& step_prior,
                                 EstimateRecord* rec);
  // Appends `rec` to `out`, or keeps it while it waits for a bridge; resolves a waiting gap.
  void emit(EstimateRecord rec, std::vector<EstimateRecord>* out);
  // The waiting records of a gap are lost: the pose held, appended to `out`.
  void give_up_gap(std::vector<EstimateRecord>* out);
  // A waiting record of a gap, resolved: its pose and recovery set and counted, moved to `out`.
  void place(EstimateRecord& g, const SE3& T_world_rect, Recovery recovery, std::vector<EstimateRecord>* out);
  // A quiet interval (a hover's: held, or a failure on sensor noise) ends at end_us a gap that holds a
  // failure of the scene's: the gap's motion slows from the velocity measured before it to none, and
  // its frames are interpolated on that (within max_fill_frames; else lost). Appends the gap's records
  // to `out` and returns the pose at end_us.
  [[nodiscard]] SE3 end_gap_at_quiet(std::int64_t end_us, std::vector<EstimateRecord>* out);
  // The stream ended in a gap: within max_bridge_frames its frames go on at the velocity measured
  // before it (extrapolated); else they are lost. Appends them to `out`.
  void extrapolate_gap(std::vector<EstimateRecord>* out);
  // Whether a record of the gap is (noise_only) / is not (!noise_only) a failure on sensor noise.
  [[nodiscard]] bool gap_has(bool noise_only) const;
  // The velocity a quiet-ended or extrapolated gap starts from: gap_rate_before_, none in a hover.
  [[nodiscard]] Vec6 gap_start_rate() const;
  // A gap by velocity, at the first estimate measured against its reference (a failed frame;
  // T_cur_ref: this frame relative to it): the motion from the gap's beginning to that
  // frame is the mean of the measured velocities before the gap (none if the frame before it was not
  // measured: a quiet one's predecessor's velocity is stale) and after the frame; it gives the frame's
  // pose, which becomes the reference's.
  void close_gap_by_velocity(const SE3& T_cur_ref);
  // A measured frame after a gap: places the gap's frames (on the SE3 geodesics between the poses
  // around them) and appends them to `out`.
  void close_gap(const EstimateRecord& measured, std::vector<EstimateRecord>* out);
  // Keyframe decision: this frame becomes the reference, or the old one stays.
  void decide_reference(const StepOutcome& step, EstimateRecord* rec);
  // Completes the reference's stereo matching and records the frame's stereo match count.
  void count_stereo_matches(const frontend::FrameResult& frame, EstimateRecord* rec);
  // keyframe.corner_ahead_ratio: whether the left Arc* runs through the next interval.
  void schedule_left_corners(const EstimateRecord& rec, double median_flow, int steps_since_ref);
  // trigger.max_flow_px: the next flow-capped interval from this frame's motion since the reference;
  // after a failure, trigger.failure_interval_scale.
  void schedule_flow_cap(const EstimateRecord& rec, double median_flow, std::int64_t ref_t_us);

  // The frame observer's snapshot of this estimate, if it may want it: the reference before match()
  // replaces it, the motion found, then the rest at the end of the estimate (frame_observer.cpp).
  void begin_observation();
  void observe_motion(const estimation::MotionEstimate& me);
  void end_observation(const frontend::FrameResult& frame, const SE3& prior, const EstimateRecord& rec);

  [[nodiscard]] std::int64_t clock_now() const;
  // Adds the time since the previous lap to `stage`.
  void lap(Stage stage);

  StereoRig rig_;
  estimation::EstimationConfig estimation_config_;
  PipelineConfig config_;
  std::uint64_t seed_;
  StageClock* clock_;
  std::unique_ptr<ThreadPool> pool_;  // pipeline.threads > 1 (resolved): the frontend's parallel work
  std::unique_ptr<frontend::StereoFrontend> frontend_;

  // Stream position inside the current chunk.
  std::size_t left_pos_ = 0;
  std::size_t right_pos_ = 0;
  std::uint64_t left_since_estimate_ = 0;
  std::uint64_t estimate_index_ = 0;
  bool anchored_ = false;
  std::int64_t last_estimate_us_ = 0;
  bool stream_started_ = false;

  SE3 T_world_rect_;
  // Keyframe tracking: pose of the reference frame, the last frame relative to it, frames since it.
  SE3 T_world_ref_;
  SE3 T_last_ref_;
  int frames_since_ref_ = 0;
  // Arc* runs on the left camera through the current interval (keyframe.corner_ahead_ratio).
  bool left_corners_on_ = true;
  // Constant-velocity prior: the last successful motion and its duration.
  SE3 last_T_cur_prev_;
  std::int64_t last_motion_dt_us_ = 0;
  bool has_motion_ = false;
  // trigger.max_flow_px: time of the reference frame, and the interval after which the image is
  // predicted to have moved max_flow_px (max_interval_us when no motion is known).
  std::int64_t ref_t_us_ = 0;
  std::uint32_t reference_stereo_ = 0;  // stereo features of the reference frame
  bool reference_held_ = true;          // the reference frame held the pose (anchor, quiet interval)
  std::int64_t flow_interval_us_ = 0;

  std::array<std::int64_t, kNumStages> stage_ns_{};
  std::int64_t lap_ns_ = 0;  // clock at the end of the previous lap
  std::uint64_t events_left_ = 0;
  std::uint64_t events_right_ = 0;
  std::uint64_t frames_before_anchor_ = 0;
  std::uint64_t frames_without_corners_ = 0;
  std::uint64_t late_references_ = 0;
  std::array<std::uint64_t, kNumRecoveries> recovery_counts_{};

  // failure_policy bridge: the failed frames waiting for a measured frame, and the pose and time of
  // the frame before them. Kept reference: the frames share the reference from before the gap, which
  // the next estimate is measured against. By velocity: the failed frame gap_[fill_ref_] became the
  // reference (after max_bridge_frames kept frames, or the old one was too poor to keep); the frames
  // after it keep it; the next estimate measures the motion after it. None: no gap.
  enum class GapKind : std::uint8_t { None, KeptReference, ByVelocity };
  std::vector<EstimateRecord> gap_;
  GapKind gap_kind_ = GapKind::None;  // None exactly when gap_ is empty
  std::size_t fill_ref_ = 0;          // ByVelocity: the reference's index in gap_
  void clear_gap() {
    gap_.clear();
    gap_kind_ = GapKind::None;
  }
  // Failed frames in a row kept against the current reference (the frames after fill_ref_ by velocity).
  [[nodiscard]] std::size_t kept_in_gap() const noexcept {
    return gap_kind_ == GapKind::ByVelocity ? gap_.size() - fill_ref_ - 1 : gap_.size();
  }
  SE3 T_world_gap_begin_;
  std::int64_t gap_begin_us_ = 0;
  // The velocity measured just before the gap (its frame was measured; else none) [twist per µs].
  Vec6 gap_rate_before_ = Vec6::Zero();
  bool last_measured_ = false;          // the previous frame's motion was measured
  std::int64_t interval_begin_us_ = 0;  // time of the frame before the current one

  FrameObserver* observer_ = nullptr;
  std::unique_ptr<FrameSnapshot> snapshot_;  // while an estimate is observed
  // With an observer: the frame of a successful recovery attempt (what it is shown), until the
  // estimate ends.
  std::unique_ptr<frontend::FrameResult> recovered_frame_;
};

// Motion `T` over `dt_from_us`, rescaled to `dt_to_us` on the SE3 geodesic (constant velocity).
[[nodiscard]] SE3 scale_motion(const SE3& T, std::int64_t dt_from_us, std::int64_t dt_to_us) noexcept;

}  // namespace esvo::pipeline
