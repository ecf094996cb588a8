#include "esvo/app/run.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <future>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/logging.hpp"
#include "esvo/common/thread_pool.hpp"
#include "esvo/common/time.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/eval/evaluate.hpp"
#include "esvo/eval/report_json.hpp"
#include "esvo/eval/stillness.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/reference.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/io/trajectory_io.hpp"
#include "esvo/pipeline/odometry.hpp"
#include "outputs.hpp"
#include "sim_json.hpp"

namespace esvo::app {
namespace fs = std::filesystem;

namespace {

class SteadyClock final : public pipeline::StageClock {
 public:
  std::int64_t now_ns() override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

// Raw <-> rectified table of one camera: the dataset's official forward map when one was loaded
// (rectification = maps), else the calibrated model.
RectificationLut rectification_lut(const std::optional<RectificationLut>& map, const CameraModel& raw,
                                   const SO3& R_rect_raw, const StereoRig& rig) {
  return map ? *map : RectificationLut(raw, R_rect_raw, rig.K_rect, rig.rect_size);
}

// What a run keeps of its estimates: the totals, the poses of trajectory.tum, and estimates.jsonl,
// streamed as the estimates come (a few dozen bytes kept per estimate; events are never kept).
class EstimateLog {
 public:
  // `estimates_path` empty: no estimates.jsonl.
  EstimateLog(const StereoRig& rig, const fs::path& estimates_path)
      : T_rect_raw_(rig.R_rect_left, Vec3::Zero()), T_raw_rect_(T_rect_raw_.inverse()) {
    if (!estimates_path.empty()) estimates_.emplace(estimates_path);
  }

  // Takes every record out of `records`.
  void add(std::vector<pipeline::EstimateRecord>* records) {
    for (const pipeline::EstimateRecord& r : *records) {
      tally_.add(r);
      t_us_.push_back(r.t_us);
      // world = raw left camera at the first estimate: T_world_raw(t) = T_raw_rect · T_world_rect(t) · T_rect_raw.
      poses_raw_.push_back(T_raw_rect_ * r.T_world_rect * T_rect_raw_);
      if (estimates_) estimates_->stream() << estimate_json(r).dump() << '\n';
    }
    records->clear();
  }

  // Writes trajectory.tum and completes estimates.jsonl.
  void write(const fs::path& trajectory_path, io::DatasetKind kind) {
    io::write_tum(trajectory_path, t_us_, poses_raw_, trajectory_header(kind));
    if (estimates_) estimates_->commit();
  }

  [[nodiscard]] const EstimateTally& tally() const noexcept { return tally_; }
  [[nodiscard]] const std::vector<std::int64_t>& t_us() const noexcept { return t_us_; }
  [[nodiscard]] const std::vector<SE3>& poses_raw() const noexcept { return poses_raw_; }

 private:
  SE3 T_rect_raw_;
  SE3 T_raw_rect_;
  std::optional<io::AtomicFile> estimates_;
  EstimateTally tally_;
  std::vector<std::int64_t> t_us_;
  std::vector<SE3> poses_raw_;
};

// Reads the cursor's next chunk on a thread of its own while the caller processes the current one.
// While it lives, every call into the source (HDF5: not thread-safe in Debian's build) is made on
// that thread, one at a time. The chunks are the cursor's, in its order: results cannot change.
class ChunkPrefetcher {
 public:
  explicit ChunkPrefetcher(io::ChunkCursor& cursor) : cursor_(cursor), thread_([this] { read_ahead(); }) {}
  ~ChunkPrefetcher() {
    {
      const std::lock_guard lock(mutex_);
      stop_ = true;
    }
    changed_.notify_all();
    thread_.join();
  }
  ChunkPrefetcher(const ChunkPrefetcher&) = delete;
  ChunkPrefetcher& operator=(const ChunkPrefetcher&) = delete;

  // The next chunk into `out` (its old buffers are reused for the one after) and the cursor's
  // fraction done after it; false at the end. Rethrows the reader's exception.
  bool next(StereoEventChunk* out, double* fraction) {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return full_; });
    if (error_) std::rethrow_exception(error_);
    if (!more_) return false;
    std::swap(*out, slot_);
    *fraction = fraction_;
    full_ = false;
    lock.unlock();
    changed_.notify_all();
    return true;
  }

 private:
  void read_ahead() {
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        changed_.wait(lock, [this] { return stop_ || !full_; });
        if (stop_) return;
      }
      // slot_ is this thread's until full_ is set.
      bool more = false;
      double fraction = 1.0;
      std::exception_ptr error;
      try {
        more = cursor_.next(&slot_);
        fraction = cursor_.fraction_done();
      } catch (...) {
        error = std::current_exception();
      }
      {
        const std::lock_guard lock(mutex_);
        full_ = true;
        more_ = more;
        fraction_ = fraction;
        error_ = error;
      }
      changed_.notify_all();
      if (!more || error) return;
    }
  }

  io::ChunkCursor& cursor_;
  std::mutex mutex_;
  std::condition_variable changed_;
  StereoEventChunk slot_;
  bool full_ = false;
  bool more_ = false;
  bool stop_ = false;
  double fraction_ = 0.0;
  std::exception_ptr error_;
  std::thread thread_;  // last: started once the members above exist
};

// Streams the sequence through the odometry in reader chunks (read ahead on a thread of their own
// with `prefetch`); returns the wall time [s].
double run_odometry(const io::OpenedSequence& seq, std::int64_t chunk_us, bool prefetch, pipeline::VisualOdometry* vo,
                    EstimateLog* log, ProgressSink* progress) {
  std::vector<pipeline::EstimateRecord> records;
  const auto wall_start = std::chrono::steady_clock::now();
  io::ChunkCursor cursor(*seq.source, chunk_us, seq.window);
  StereoEventChunk chunk;
  if (prefetch) {
    ChunkPrefetcher reader(cursor);
    double fraction = 0.0;
    while (reader.next(&chunk, &fraction)) {
      vo->process(chunk, &records);
      log->add(&records);
      if (progress != nullptr) progress->update(fraction, vo->events_processed());
    }
  } else {
    while (cursor.next(&chunk)) {
      vo->process(chunk, &records);
      log->add(&records);
      if (progress != nullptr) progress->update(cursor.fraction_done(), vo->events_processed());
    }
  }
  vo->finish(seq.window.end_us, &records);
  log->add(&records);
  if (progress != nullptr) progress->finish();
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
}

// The estimate's drift over the hover intervals of a simulated sequence (evaluation.hover).
OrderedJson hover_json(const std::vector<TimeWindow>& hovers, const EstimateLog& log) {
  OrderedJson list = OrderedJson::array();
  double max_drift = 0.0;
  for (const eval::StillDrift& d : eval::still_drift(log.t_us(), log.poses_raw(), hovers)) {
    list.push_back({{"t_us", {d.interval.begin_us, d.interval.end_us}}, {"poses", d.poses}, {"drift_m", d.drift_m}});
    max_drift = std::max(max_drift, d.drift_m);
  }
  return {{"source", "sim.json"}, {"intervals", list}, {"max_drift_m", max_drift}};
}

struct Evaluation {
  OrderedJson json;                // metrics.json "evaluation"
  std::optional<DataError> error;  // raised once metrics.json is written
};

// The evaluation against the reference (CLI > config > discovery), read back from the written
// trajectory so that `esvo-cli eval` on the outputs gives the same numbers; fills `summary`'s figures.
Evaluation evaluate_run(const config::RunConfig& config, const io::OpenedSequence& seq, const fs::path& trajectory_path,
                        const EstimateLog& log, RunSummary* summary) {
  Evaluation ev;
  if (!config.evaluation.enabled) {
    ev.json = {{"skipped", "disabled (--no-eval or /evaluation/enabled)"}};
    return ev;
  }
  if (seq.reference_path.empty()) {
    ev.json = {{"skipped", "no reference given or found"}};
    return ev;
  }
  if (!summary->has_valid_pose()) {
    ev.json = {{"skipped", "no valid pose"}};
    return ev;
  }
  eval::EvalOptions options = eval::options_from_config(config.evaluation);
  eval::EvaluationJsonInfo json_info;
  json_info.reference = seq.reference_path.string();
  json_info.alignment_source = "config";
  if (!config.input.ref_extrinsic.empty()) {
    options.T_ref_cam = io::load_ref_extrinsic(config.input.ref_extrinsic, seq.calibration_path);
    json_info.ref_extrinsic_source = config.input.ref_extrinsic;
  }
  try {
    const io::Trajectory reference = io::load_reference(seq.reference_path);
    const io::Trajectory estimate = io::read_tum(trajectory_path);
    const eval::EvaluationResult result = eval::evaluate(estimate, reference, options);
    ev.json = eval::evaluation_to_json(result, json_info);
    const std::vector<TimeWindow> hovers = simulated_hover_intervals(seq.files.dir);
    if (!hovers.empty()) ev.json["hover"] = hover_json(hovers, log);
    summary->evaluated = true;
    summary->paper_t_pct = result.paper.t_pct;
    summary->paper_r_deg_per_m = result.paper.r_deg_per_m;
    summary->ate_trans_rmse_m = result.ate.trans.rmse;
    summary->path_ratio = result.path_length.ratio;
  } catch (const DataError& e) {
    ev.json = {{"error", e.what()}};
    ev.error.emplace(e.what());
  }
  return ev;
}

}  // namespace

RunSummary run_sequence(const config::RunConfig& config, const fs::path& output_dir, ProgressSink* progress,
                        const DebugFrameSpec* debug_frames) {
  const std::string resolved = config::to_json_string(config);
  const io::OpenedSequence seq = io::open_sequence(config.input);
  const io::SequenceInfo info = seq.source->info();
  logger().info("run: {} ({}x{}), window [{}, {}) s", info.description, info.sensor.width_px, info.sensor.height_px,
                format_us_as_seconds(seq.window.begin_us), format_us_as_seconds(seq.window.end_us));

  SteadyClock clock;
  // The two cameras' tables at once when the run has threads to spare (each is a pass over its sensor).
  const bool threads = resolve_thread_count(config.pipeline.threads) > 1;
  std::future<RectificationLut> right_lut = std::async(threads ? std::launch::async : std::launch::deferred, [&] {
    return rectification_lut(seq.right_map, seq.rig.right, seq.rig.R_rect_right, seq.rig);
  });
  RectificationLut left_lut = rectification_lut(seq.left_map, seq.rig.left, seq.rig.R_rect_left, seq.rig);
  pipeline::VisualOdometry vo(seq.rig, std::move(left_lut), right_lut.get(), config.frontend, config.estimation,
                              config.pipeline, config.random_seed, &clock);
  std::optional<DebugFrameWriter> frame_writer;
  if (debug_frames != nullptr) {
    frame_writer.emplace(*debug_frames, output_dir / "debug_frames", seq.rig.R_rect_left);
    vo.set_frame_observer(&*frame_writer);
  }
  EstimateLog log(seq.rig, config.output.write_estimates ? output_dir / "estimates.jsonl" : fs::path());
  const double wall_s = run_odometry(seq, config.input.read_chunk_us, /*prefetch=*/threads, &vo, &log, progress);
  const fs::path trajectory_path = output_dir / "trajectory.tum";
  log.write(trajectory_path, seq.kind);

  RunSummary summary;
  const EstimateTally& tally = log.tally();
  summary.estimates = tally.estimates;
  summary.ok = tally.ok;
  summary.held = tally.held;
  summary.failed = tally.failed;
  Evaluation evaluation = evaluate_run(config, seq, trajectory_path, log, &summary);

  RunMetrics metrics;
  metrics.resolved_config = resolved;
  // The thread count never changes a result: the hash is that of the config with it at its default.
  config::RunConfig hashed = config;
  hashed.pipeline.threads = pipeline::PipelineConfig{}.threads;
  metrics.hashed_config = config::to_json_string(hashed);
  metrics.threads = resolve_thread_count(config.pipeline.threads);
  metrics.seed = config.random_seed;
  metrics.kind = seq.kind;
  metrics.path = seq.files.dir.string();
  metrics.name = seq.name;
  metrics.window = seq.window;
  metrics.width_px = info.sensor.width_px;
  metrics.height_px = info.sensor.height_px;
  metrics.events_left = vo.events_left();
  metrics.events_right = vo.events_right();
  metrics.tally = tally;
  metrics.dropped_events = seq.source->counters().dropped_unsorted;
  metrics.frames_before_anchor = vo.frames_before_anchor();
  metrics.frames_without_corners = vo.frames_without_corners();
  metrics.late_references = vo.late_references();
  const auto& recovery = vo.recovery_counts();
  metrics.intervals_recovered = recovery[static_cast<std::size_t>(pipeline::Recovery::Recovered)];
  metrics.intervals_bridged = recovery[static_cast<std::size_t>(pipeline::Recovery::Bridged)];
  metrics.intervals_interpolated = recovery[static_cast<std::size_t>(pipeline::Recovery::Interpolated)];
  metrics.intervals_extrapolated = recovery[static_cast<std::size_t>(pipeline::Recovery::Extrapolated)];
  metrics.intervals_lost = recovery[static_cast<std::size_t>(pipeline::Recovery::Lost)];
  metrics.intervals_quiet = recovery[static_cast<std::size_t>(pipeline::Recovery::Quiet)];
  metrics.evaluation = std::move(evaluation.json);
  metrics.wall_s = wall_s;
  metrics.stage_ns = vo.stage_ns();
  io::write_file_atomic(output_dir / "metrics.json", metrics_json(metrics).dump(2) + "\n");
  io::write_file_atomic(output_dir / "config.resolved.json", resolved);

  summary.realtime_factor = realtime_factor(seq.window, wall_s);
  summary.events_per_s = events_per_second(vo.events_processed(), wall_s);
  if (frame_writer) summary.debug_frames = frame_writer->written();
  if (evaluation.error) throw *evaluation.error;
  return summary;
}

}  // namespace esvo::app
