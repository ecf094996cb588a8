#pragma once
// Configuration of the odometry pipeline: estimate trigger, keyframe tracking, failure policy and the
// world anchor.

#include <cstdint>
#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::pipeline {

// What a failed estimate (after its recovery attempt) does to the pose:
//   bridge: the frame keeps the reference, so the next estimate against it measures the motion across
//           the failed interval; once one succeeds, the poses of the failed frames in between are
//           interpolated on SE3 between the measured poses on both sides ("bridged"). After
//           recovery.max_bridge_frames failures in a row (or with a poor reference) the failed frame
//           becomes the reference; once a later frame is measured against it, the motion from the
//           last measured pose to it is the mean of the measured velocities before and after
//           ("interpolated"). A gap that a quiet interval ends slows from the velocity before it to
//           none ("interpolated"); one still open at the stream's end goes on at the velocity before
//           it, if at most recovery.max_bridge_frames long ("extrapolated"). A failure of the scene's
//           after failures on sensor noise ("quiet", held) begins a new gap, from rest, at the last of
//           them. A gap longer than recovery.max_fill_frames, or one of quiet failures whose
//           reference changed, holds the pose ("lost"; "quiet" for the quiet failures).
//   hold / constant_velocity: the pose is held / moved by the last motion; the failed frame becomes
//           the reference (unless keyframe.retain_on_failure); every such interval is "lost".
enum class FailurePolicy { Hold, ConstantVelocity, Bridge };
inline constexpr config::EnumNames<FailurePolicy, 3> kFailurePolicyNames{
    {{"hold", FailurePolicy::Hold},
     {"constant_velocity", FailurePolicy::ConstantVelocity},
     {"bridge", FailurePolicy::Bridge}}};

struct TriggerConfig {
  int events_per_estimate = 10'000;        // N left events per estimate (paper: 10 000 MVSEC, 150 000 DSEC)
  std::int64_t max_interval_us = 100'000;  // also estimate when this much time passed ...
  int min_events = 1'000;                  // ... with at least this many new left events
  // A failed estimate (any trigger) that stays unmeasured counts as quiet, not lost, when its left
  // events less the sensor noise (estimated from the pixels that fired with no active neighbour,
  // frontend/event_activity.hpp), counted per max_interval_us, are fewer than min_events. Background
  // noise and hot pixels (0.3 Hz per pixel is ~2 800 events per 100 ms on a 346x260 sensor) keep a
  // hover above min_events, and its estimates fail on noise. A gap with such an interval is not
  // interpolated (a hover would be filled with motion): its poses are held. The trigger does not
  // depend on it. false: every such failure is lost, and gaps are interpolated whatever their events.
  bool discount_noise = true;
  // Whether a failed interval of dt_us, whose left events less the sensor noise are scene_events, was
  // sensor noise only (see discount_noise): fewer than min_events scene events per max_interval_us.
  [[nodiscard]] bool noise_only(double scene_events, std::int64_t dt_us) const noexcept {
    return discount_noise && dt_us > 0 &&
           scene_events * (static_cast<double>(max_interval_us) / static_cast<double>(dt_us)) < min_events;
  }
  // Flow cap (0 = off): also estimate once the image has moved about this far since the previous
  // estimate, predicted from the last measured motion (median inlier flow per unit time), but not
  // sooner than min_interval_us. N events cover a fixed image motion only while the scene's event
  // density holds: in a sparse scene (few edges, low contrast) the max interval lets the image move
  // farther than the temporal search reaches. These estimates need no min_events (the image moves).
  double max_flow_px = 0.0;
  std::int64_t min_interval_us = 10'000;
  // After a failed estimate that was not sensor noise, the next interval is at most this share of the
  // current one (the flow-capped interval, else max_interval_us), never below min_interval_us; 1 = off.
  // While tracking is lost the motion is unknown, and a fast turn leaves the image farther than the
  // temporal search reaches at every interval of the measured rate: shorter ones bring it back within
  // reach (on a simulated flight at 50 deg/s, 58 lost intervals became none). The next measured
  // motion sets the interval again.
  double failure_interval_scale = 1.0;
  bool operator==(const TriggerConfig&) const = default;
  // min_events <= events_per_estimate: a max-interval estimate sees fewer than events_per_estimate
  // new events, so with more required it would always hold the pose.
  // min_interval_us <= max_interval_us: the flow cap lies between the two.
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    std::vector<ConfigIssue> issues;
    if (min_events > events_per_estimate) {
      issues.push_back(config::violated("/min_events", min_events,
                                        fmt::format("min_events <= events_per_estimate ({})", events_per_estimate)));
    }
    if (min_interval_us > max_interval_us) {
      issues.push_back(config::violated("/min_interval_us", min_interval_us,
                                        fmt::format("min_interval_us <= max_interval_us ({})", max_interval_us)));
    }
    return issues;
  }
};

// Keyframe-style tracking: the frame of the previous estimate stays the matching reference while the
// image motion since it is small (sub-pixel matching noise then dominates a frame-to-frame motion);
// the current frame becomes the reference once the median image flow of the inliers reaches
// min_flow_px, or after max_frames frames, or when fewer than min_inliers inliers remain.
// min_flow_px = 0: every frame is the next reference (plain frame-to-frame).
struct KeyframeConfig {
  double min_flow_px = 4.0;
  int max_frames = 10;
  int min_inliers = 8;
  bool retain_on_failure = false;  // a failed estimate keeps the reference (the next one covers the gap)
  // failure_policy bridge: only a reference with this many stereo features, not made in a quiet
  // interval (a hover: from a few hundred events), is kept across a failure; a poorer one is the
  // likely cause, and the failed frame replaces it.
  int min_kept_stereo = 100;
  // Median inlier flow since the reference below this [px]: the camera is taken as standing still
  // (the estimate is replaced by no motion; hover). 0 disables it.
  double still_flow_px = 0.3;
  // Corners only where a reference may follow (0 = off: Arc* runs through every interval). With
  // deferred references (dense row stereo, dense tracking) only a frame that becomes the reference
  // reads the corners of the interval before it. With this ratio r > 0, Arc* runs on the left camera
  // through the next interval only if that frame may become one: the last estimate failed or held the
  // pose, or its inlier flow extrapolated at constant speed to the next frame reaches r * min_flow_px,
  // or its inliers are below min_inliers / r, or the next frame reaches max_frames. A frame that
  // should become the reference but has no corners keeps the old one instead (and Arc* runs on).
  // 0.9: event maps + Arc* 37 -> 18 ns/event on a simulated MVSEC flight, trajectory unchanged.
  double corner_ahead_ratio = 0.9;
  bool operator==(const KeyframeConfig&) const = default;
  // still_flow_px < min_flow_px (when both are on): else a frame that moved enough to become the
  // reference would be taken as standing still, and its motion lost.
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    if (min_flow_px <= 0.0 || still_flow_px <= 0.0 || still_flow_px < min_flow_px) return {};
    return {config::violated("/still_flow_px", still_flow_px,
                             fmt::format("still_flow_px < min_flow_px ({})", min_flow_px))};
  }
};

// A failed estimate is tried once more before the failure policy applies: the temporal search radius
// is widened around the constant-velocity prediction (fast motion leaves the features farther from
// it) and RANSAC runs with a wider inlier gate and fewer required inliers (sparse or blurred frames
// have fewer, noisier tracks). A frame that succeeds then is "recovered".
struct RecoveryConfig {
  bool enabled = true;
  double search_radius_scale = 2.0;  // temporal.search_radius_px times this
  double inlier_threshold_px = 2.0;  // RANSAC inlier gate of the retry
  int min_inliers = 10;              // inliers the retry needs
  int max_bridge_frames = 5;         // failure_policy bridge: failed frames in a row kept against one reference
  // failure_policy bridge: the longest gap (failed frames in a row) whose unmeasured motion is
  // interpolated from the measured velocities on both sides once a frame after it is measured (or a
  // quiet interval ends it); a longer gap is lost (its pose held). 1: only a single failed frame whose
  // reference was too poor to keep.
  int max_fill_frames = 20;
  bool operator==(const RecoveryConfig&) const = default;
};

struct PipelineConfig {
  TriggerConfig trigger;
  KeyframeConfig keyframe;
  RecoveryConfig recovery;
  FailurePolicy failure_policy = FailurePolicy::Bridge;
  // The world is anchored at the first frame with at least this many stereo matches (0: the first
  // frame). Earlier frames are no estimates: nothing can be measured against them. 200: the first
  // frames, while the event maps fill, have a few dozen and make a poor first reference (a 1.5 s
  // simulated DSEC clip anchored on 41: t % 6.5, against 2.8 with 200).
  int anchor_min_stereo = 200;
  // Threads of one run (0: the machine's cores; 1: all in the calling thread). No result depends on it.
  int threads = 0;
  bool operator==(const PipelineConfig&) const = default;
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    std::vector<ConfigIssue> issues = config::prefixed("/trigger", trigger.check());
    for (ConfigIssue& i : config::prefixed("/keyframe", keyframe.check())) issues.push_back(std::move(i));
    return issues;
  }
};

template <class V>
void visit_fields(V& v, TriggerConfig& c) {
  v.field("events_per_estimate", c.events_per_estimate, "left events per estimate (N)", config::at_least(1));
  v.field("max_interval_us", c.max_interval_us, "maximum time between estimates [µs]",
          config::greater_than<std::int64_t>(0));
  v.field("min_events", c.min_events, "minimum new left events for a max-interval estimate", config::at_least(0));
  v.field("discount_noise", c.discount_noise,
          "a failed estimate with fewer than min_events once the sensor noise (estimated from isolated "
          "pixels) is discounted is quiet, not lost, and not interpolated");
  v.field("max_flow_px", c.max_flow_px,
          "also estimate once the predicted image flow since the previous estimate reaches this [px]; 0 = off",
          config::at_least(0.0));
  v.field("min_interval_us", c.min_interval_us, "the flow cap never triggers sooner than this [µs]",
          config::at_least<std::int64_t>(1));
  v.field("failure_interval_scale", c.failure_interval_scale,
          "after a failed estimate (not sensor noise) the next interval is at most this share of the current "
          "one, not below min_interval_us; 1 = off",
          config::in_range(0.05, 1.0));
}
template <class V>
void visit_fields(V& v, KeyframeConfig& c) {
  v.field("min_flow_px", c.min_flow_px, "new reference once the median inlier flow reaches this [px]; 0: every frame",
          config::at_least(0.0));
  v.field("max_frames", c.max_frames, "new reference after at most this many frames", config::at_least(1));
  v.field("min_inliers", c.min_inliers, "new reference when fewer inliers remain", config::at_least(0));
  v.field("still_flow_px", c.still_flow_px, "median inlier flow below this [px]: no motion (hover); 0 = off",
          config::at_least(0.0));
  v.field("min_kept_stereo", c.min_kept_stereo,
          "failure_policy bridge: the reference is kept across a failure only with this many stereo features",
          config::at_least(0));
  v.field("retain_on_failure", c.retain_on_failure,
          "after a failed estimate keep the reference (the next estimate then spans the failed interval)");
  v.field("corner_ahead_ratio", c.corner_ahead_ratio,
          "> 0: Arc* runs only through intervals whose frame may become the reference (predicted flow >= "
          "ratio * min_flow_px, inliers < min_inliers / ratio, a failure, max_frames); 0 = always",
          config::in_range(0.0, 1.0));
}
template <class V>
void visit_fields(V& v, RecoveryConfig& c) {
  v.field("enabled", c.enabled, "retry a failed estimate with a wider search and inlier gate");
  v.field("search_radius_scale", c.search_radius_scale, "retry: temporal search radius times this",
          config::in_range(1.0, 8.0));
  v.field("inlier_threshold_px", c.inlier_threshold_px, "retry: RANSAC inlier threshold [px]",
          config::greater_than(0.0));
  v.field("min_inliers", c.min_inliers, "retry: inliers needed", config::at_least(3));
  v.field("max_bridge_frames", c.max_bridge_frames,
          "failure_policy bridge: failed frames in a row kept against one reference (measured across by "
          "the next estimate); one more becomes the reference",
          config::in_range(1, 1000));
  v.field("max_fill_frames", c.max_fill_frames,
          "failure_policy bridge: longest gap whose motion is interpolated from the measured velocities "
          "on both sides (failed frames in a row; a quiet interval after it: none); longer gaps are lost "
          "(the pose is held)",
          config::in_range(1, 1000));
}
template <class V>
void visit_fields(V& v, PipelineConfig& c) {
  v.object("trigger", c.trigger, "adaptive estimate trigger");
  v.object("keyframe", c.keyframe, "keyframe-style tracking against an older reference frame");
  v.object("recovery", c.recovery, "second attempt of a failed estimate");
  v.enumeration("failure_policy", c.failure_policy, kFailurePolicyNames,
                "after a failed estimate: bridge (measure across it, interpolate), hold, or constant_velocity");
  v.field("anchor_min_stereo", c.anchor_min_stereo,
          "anchor the world at the first frame with at least this many stereo matches (0: the first frame)",
          config::at_least(0));
  v.field("threads", c.threads,
          "threads of the run: 0 = the machine's cores, 1 = single-threaded; outputs are identical for every count",
          config::in_range(0, 256));
}

}  // namespace esvo::pipeline
