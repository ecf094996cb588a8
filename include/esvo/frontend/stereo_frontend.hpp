#pragma once
// The stereo frontend of the VO core: per-camera event maps + Arc*, the corners since the previous
// estimate, and at each estimate time the features, descriptors, stereo / temporal / circular matches.
//
// Memory is bounded whatever the sequence length: the maps (sensor-sized), the corners since the
// previous frame (capped by features.max_buffered_corners, oldest dropped), and the previous frame's
// stereo features.

#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/matching.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "esvo/geometry/stereo_features.hpp"
#include "esvo/geometry/stereo_rig.hpp"

namespace esvo {
class ThreadPool;
}  // namespace esvo

namespace esvo::frontend {

// corners_left / corners_right: the Arc* corners of each camera in the frame's corner window. With
// stereo.mode = dense_row the right camera's Arc* test is not run (its corners are never used; its
// event maps are updated all the same), so corners_right is 0 there.
// features_left / stereo_matches: the frame's left features and those with a stereo match; with
// reference_deferred (dense row stereo and dense temporal tracking) the features are selected and
// matched only if the frame becomes the reference (StereoFrontend::finish_reference() returns the
// number of matches, current_left_features() then holds the features), and both are 0 here.
// tracked_stereo_matches: dense temporal tracking, the tracked left positions with a stereo match.
struct FrameStats {
  std::uint32_t corners_left = 0, corners_right = 0, features_left = 0, stereo_matches = 0, tracked_stereo_matches = 0,
                temporal_matches = 0, circular_matches = 0;
  bool reference_deferred = false;
};

struct FrameResult {
  FrameStats stats;
  std::vector<QuadMatch> quads;
};

class StereoFrontend {
 public:
  // The LUTs are those of rig.left / rig.right (raw sizes must equal the cameras' sensors: esvo::Error).
  // With `pool` (more than one thread), the two cameras' maps and surfaces are built at once, and the
  // frontend then runs in parallel on it (set_thread_pool).
  StereoFrontend(const StereoRig& rig, RectificationLut left_lut, RectificationLut right_lut,
                 const FrontendConfig& config, ThreadPool* pool = nullptr);

  // Feeds events [begin, end) of one camera's chunk, in time order (updates the event maps, runs
  // Arc*, keeps the corners; the right camera in stereo.mode dense_row: the maps only). Throws DataError for an event
  // outside the sensor.
  void process(CameraId camera, const EventChunk& chunk, std::size_t begin, std::size_t end);
  // process() of both cameras' ranges, the two concurrently with a thread pool (the cameras' maps,
  // Arc* and corners are independent). The left camera's error is the one thrown if both fail.
  void process_both(const EventChunk& left, std::size_t left_begin, std::size_t left_end, const EventChunk& right,
                    std::size_t right_begin, std::size_t right_end);

  // With a pool of more than one thread (owned by the caller, outliving the frontend's use of it),
  // process_both() runs the cameras concurrently, and the frames' per-feature searches run in
  // parallel (each feature's searches are pure functions of the frame's maps; the results are
  // gathered in feature order, so every output equals the sequential one). nullptr: sequential.
  void set_thread_pool(ThreadPool* pool);

  // Builds the frame at estimate time t_us (all events with t < t_us have been processed): selects
  // the features (corners in [previous frame, t_us) or [t_us - corner_window, t_us), newest first,
  // dedup, bucketing), computes descriptors, temporally matches the reference frame's stereo
  // features (predicted motion T_cur_prev if given, else identity), circular check. This frame's
  // stereo matches become the reference for the next call (see finish_reference()).
  FrameResult make_frame(std::int64_t t_us, const SE3* predicted_T_cur_prev);

  // Keyframe-style tracking: undoes the promotion done by the last make_frame, so that the next
  // frame is matched against the same reference frame as the last one (the "previous" frame of the
  // next make_frame stays the older reference; predictions passed to it are then reference-relative).
  // No effect (returns false) if the last frame had no reference to keep.
  bool retain_reference() noexcept;
  // Whether retain_reference() would keep a reference now.
  [[nodiscard]] bool can_retain_reference() const noexcept { return can_retain_; }
  // Failure recovery: the temporal tracking of the last make_frame once more, at the same maps and
  // time, from another prediction and with the search radius times `radius_scale` (the frame's
  // features and the reference are unchanged). Only right after make_frame (before process(),
  // retain_reference() or finish_reference()), with dense temporal tracking and deferred references
  // (the defaults); nullopt otherwise or without a reference.
  [[nodiscard]] std::optional<FrameResult> retrack(const SE3* predicted_T_cur_prev, double radius_scale);

  // The number of stereo features of the reference. With FrameStats::reference_deferred, make_frame
  // leaves the stereo matching of its features out (they are needed only if the frame becomes the
  // reference) and this matches them, at the maps and time of that make_frame. Callers call it once
  // the keyframe decision is taken (after retain_reference(), if any); process(), make_frame() and
  // previous_features() call it themselves first, so results never depend on it.
  std::uint32_t finish_reference();

  // Whether frames defer their feature selection and stereo matching to finish_reference() (dense
  // row stereo with dense temporal tracking): their corners are then read only by frames that
  // become the reference.
  [[nodiscard]] bool defers_references() const noexcept {
    return config_.stereo.mode == StereoMode::DenseRow && config_.temporal.mode == TemporalMode::Dense;
  }
  // Whether process() runs Arc* on the left camera (default on). Off, the left event maps are
  // updated exactly as with it (so later corners are the same), but no corner is kept: a frame made
  // after an interval without detection has no features (corners_left = 0) and must not become the
  // reference. For callers that know the next frame will only track (see defers_references()).
  void set_left_corner_detection(bool on) noexcept { detect_left_ = on; }

  // Introspection (tests, diagnostics).
  [[nodiscard]] const ArcStarDetector& maps(CameraId camera) const noexcept { return cam(camera).maps; }
  [[nodiscard]] const RectifiedTimeSurface& surface(CameraId camera) const noexcept { return cam(camera).surface; }
  // The reference frame's stereo features (matched first if deferred).
  [[nodiscard]] const std::vector<StereoFeature>& previous_features() {
    finish_reference();
    return prev_;
  }
  // The left features of the last frame that selected them (with deferred references: the last
  // finished reference).
  [[nodiscard]] const std::vector<FeaturePoint>& current_left_features() const noexcept { return left_features_; }
  [[nodiscard]] std::uint64_t dropped_corners() const noexcept { return left_.dropped + right_.dropped; }
  [[nodiscard]] std::size_t buffered_corners(CameraId camera) const noexcept { return cam(camera).corners.size(); }
  [[nodiscard]] const RectifiedStereoCamera& rectified_camera() const noexcept { return rect_cam_; }

 private:
  struct Corner {
    std::int64_t t_us;
    std::uint16_t x, y;
  };
  struct Camera {
    ArcStarDetector maps;
    RectificationLut lut;
    RectifiedTimeSurface surface;
    std::vector<Corner> corners;  // time order
    std::uint64_t dropped = 0;    // corners dropped from the full buffer
  };
  // One previous feature's searches in track_dense (the parallel path): what the sequential loop
  // would compute for it, before the dedup of the tracked positions (applied afterwards, in order).
  struct DenseTrack {
    bool left = false;  // L(t) found (f holds it)
    FeaturePoint f;
    std::optional<Vec2> right;
    std::optional<StereoFeature> stereo;
    bool range_empty = false;  // the local disparity window left nothing to search
  };
  [[nodiscard]] Camera& cam(CameraId id) noexcept { return id == CameraId::Left ? left_ : right_; }
  [[nodiscard]] const Camera& cam(CameraId id) const noexcept { return id == CameraId::Left ? left_ : right_; }
  // Features of one camera from its corners in [lo, t_us), newest first.
  void track_dense(const std::vector<PredictedFeature>& predicted, std::int64_t t_us, double radius_scale,
                   FrameResult* result);
  // track_dense with the per-feature searches on the pool.
  void track_dense_parallel(const std::vector<PredictedFeature>& predicted, std::int64_t t_us, FrameResult* result);
  // The searches of track_dense for previous feature j (DenseTrack).
  void track_one(std::size_t j, const PredictedFeature& predicted, std::int64_t t_us, DenseRowScratch* scratch,
                 DenseTrack* out) const;
  // fn(i, worker) for every i in [0, n) on the pool, in blocks of items adjacent in image row (row(i)):
  // each block is one thread's, so a thread reads few rows of the surfaces' memos (handing items out
  // one by one made every core read every row: 7-9 % more CPU time at 2 threads on the MVSEC- and
  // DSEC-like sequences). Blocks are handed out as threads free up. fn writes per-index results only.
  template <class Row, class Fn>
  void for_each_by_row(std::size_t n, Row&& row, Fn&& fn);  // defined in stereo_frontend.cpp
  // The stereo matches of `features` at t_us (index order) into `out`, the searches on the pool.
  void match_rows_parallel(const std::vector<FeaturePoint>& features, std::int64_t t_us,
                           std::vector<StereoFeature>* out);
  void process_camera(CameraId camera, const EventChunk& chunk, std::size_t begin, std::size_t end);
  // Appends event i of `chunk` to c's corner buffer (the oldest half dropped when it is full).
  void add_corner(Camera& c, const EventChunk& chunk, std::size_t i);
  [[nodiscard]] bool parallel() const noexcept;
  std::uint32_t select_features(Camera& c, std::int64_t lo, std::int64_t t_us, bool bucketing,
                                std::vector<FeaturePoint>* out);
  // The corners of one camera in [lo, t_us) (what select_features returns, without selecting).
  static std::uint32_t count_corners(const Camera& c, std::int64_t lo, std::int64_t t_us) noexcept;
  void forget_corners_before(std::int64_t keep_from) noexcept;

  FrontendConfig config_;
  RectifiedStereoCamera rect_cam_;
  Camera left_;
  Camera right_;
  FeatureSelector selector_;
  DisparityRange disparity_;
  DenseRowScratch scratch_;
  std::vector<FeaturePoint> left_features_;
  std::vector<FeaturePoint> right_features_;
  std::vector<StereoFeature> cur_;
  std::vector<StereoFeature> prev_;
  // The last frame's features are still to be selected (corners in [pending_lo_, reference_t_us_))
  // and stereo matched; they then replace prev_, and the corners before pending_keep_from_ go.
  bool reference_pending_ = false;
  std::int64_t reference_t_us_ = 0;
  std::int64_t pending_lo_ = 0;
  std::int64_t pending_keep_from_ = 0;
  bool have_prev_ = false;
  bool can_retain_ = false;  // the last make_frame replaced a reference (which cur_ now holds, if not deferred)
  bool have_frame_ = false;
  std::int64_t last_frame_us_ = 0;
  bool detect_left_ = true;
  ThreadPool* pool_ = nullptr;
  std::vector<DenseRowScratch> worker_scratch_;  // per pool thread
  std::vector<DenseTrack> tracks_;
  std::vector<std::optional<StereoFeature>> stereo_slots_;
  std::vector<std::uint32_t> by_row_, row_of_, row_start_;  // for_each_by_row()
  // process_both() on two threads: the left events that pass Arc*'s filter, and their corners, per polarity.
  std::array<std::vector<std::uint32_t>, 2> passed_;
  std::array<std::vector<std::uint32_t>, 2> split_corners_;
};

}  // namespace esvo::frontend
