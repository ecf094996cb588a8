#include "esvo/pipeline/run.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <optional>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "esvo/common/error.hpp"
#include "esvo/common/logging.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/common/time.hpp"
#include "esvo/common/version.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/eval/evaluate.hpp"
#include "esvo/eval/stillness.hpp"
#include "esvo/eval/report_json.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/reference.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/io/trajectory_io.hpp"
#include "esvo/pipeline/odometry.hpp"

namespace esvo::pipeline {
namespace fs = std::filesystem;
using OrderedJson = nlohmann::ordered_json;
using Json = nlohmann::json;

namespace {

class SteadyClock final : public StageClock {
 public:
  std::int64_t now_ns() override {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
};

// FNV-1a of the resolved config text: identifies the configuration in metrics.json.
std::string config_hash(const std::string& text) { return fmt::format("{:016x}", fnv1a64(text)); }

OrderedJson estimate_to_json(const EstimateRecord& r) {
  OrderedJson j;
  j["t_us"] = r.t_us;
  j["status"] = r.status;
  j["reference"] = r.reference;
  j["left_events"] = r.left_events;
  j["corners_left"] = r.corners_left;
  j["corners_right"] = r.corners_right;
  j["stereo_matches"] = r.stereo_matches;
  j["temporal_matches"] = r.temporal_matches;
  j["circular_matches"] = r.circular_matches;
  j["ransac_hypotheses"] = r.ransac_hypotheses;
  j["inliers"] = r.inliers;
  OrderedJson samples = OrderedJson::array();
  for (const auto& s : r.samples) samples.push_back({s[0], s[1], s[2]});
  j["samples"] = std::move(samples);
  j["rmse_px"] = std::isfinite(r.rmse_px) ? OrderedJson(r.rmse_px) : OrderedJson(nullptr);
  j["gn_iterations"] = r.gn_iterations;
  return j;
}

std::string hostname() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof(buf) - 1) != 0) return "unknown";
  return buf;
}

std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof(buf), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string kind_name(io::DatasetKind k) { return std::string(config::enum_name(io::kDatasetKindNames, k)); }

std::string time_base(io::DatasetKind k) {
  switch (k) {
    case io::DatasetKind::Mvsec:
      return "MVSEC: Unix time, llround(t_s * 1e6) us";
    case io::DatasetKind::Dsec:
      return "DSEC: t + t_offset us";
    default:
      return "input clock, us";
  }
}

// The hover intervals of a simulated sequence (sim.json next to the data, written by `simulate`);
// none for other inputs. A sim.json whose hover_intervals_us is malformed is a DataError.
std::vector<TimeWindow> simulated_hover_intervals(const fs::path& dir) {
  const fs::path path = dir / "sim.json";
  std::error_code ec;
  if (dir.empty() || !fs::is_regular_file(path, ec)) return {};
  std::vector<TimeWindow> out;
  try {
    const Json j = Json::parse(io::read_file(path));
    if (!j.contains("hover_intervals_us")) return {};
    for (const Json& w : j.at("hover_intervals_us")) {
      out.push_back({w.at(0).get<std::int64_t>(), w.at(1).get<std::int64_t>()});
    }
  } catch (const Json::exception& e) {
    throw DataError(path.string() + ": hover_intervals_us: expected [[t0_us, t1_us], ...] (" + e.what() + ")");
  }
  return out;
}

struct Counts {
  std::uint64_t corners = 0, stereo = 0, temporal = 0, circular = 0;
};

}  // namespace

RunSummary run_sequence(const config::RunConfig& config, const fs::path& output_dir, ProgressSink* progress) {
  const std::string resolved = config::to_json_string(config);
  io::OpenedSequence seq = io::open_sequence(config.input);
  const io::SequenceInfo info = seq.source->info();
  logger().info("run: {} ({}x{}), window [{}, {}) s", info.description, info.sensor.width_px, info.sensor.height_px,
                format_us_as_seconds(seq.window.begin_us), format_us_as_seconds(seq.window.end_us));

  // Raw <-> rectified tables: the dataset's official forward maps when asked for, else the model.
  RectificationLut left_lut = seq.left_map ? *seq.left_map
                                           : RectificationLut(seq.rig.left, seq.rig.R_rect_left, seq.rig.K_rect,
                                                              seq.rig.rect_size);
  RectificationLut right_lut = seq.right_map ? *seq.right_map
                                             : RectificationLut(seq.rig.right, seq.rig.R_rect_right, seq.rig.K_rect,
                                                                seq.rig.rect_size);
  SteadyClock clock;
  VisualOdometry vo(seq.rig, std::move(left_lut), std::move(right_lut), config.frontend, config.estimation,
                    config.pipeline, config.random_seed, &clock);

  // estimates.jsonl is streamed; only the poses are kept for trajectory.tum (memory per estimate is a
  // few dozen bytes; the events themselves are never accumulated).
  std::optional<io::AtomicFile> estimates_file;
  if (config.output.write_estimates) estimates_file.emplace(output_dir / "estimates.jsonl");
  std::vector<std::int64_t> t_us;
  std::vector<SE3> poses_raw;
  RunSummary summary;
  Counts counts;
  // world = raw left camera at the first estimate: T_world_raw(t) = T_raw_rect · T_world_rect(t) · T_rect_raw.
  const SE3 T_rect_raw(seq.rig.R_rect_left, Vec3::Zero());
  const SE3 T_raw_rect = T_rect_raw.inverse();

  std::vector<EstimateRecord> records;
  const auto drain = [&] {
    for (const auto& r : records) {
      ++summary.estimates;
      switch (r.kind) {
        case EstimateKind::Ok:
          ++summary.ok;
          break;
        case EstimateKind::Held:
          ++summary.held;
          break;
        case EstimateKind::Failed:
          ++summary.failed;
          break;
      }
      counts.corners += r.corners_left + r.corners_right;
      counts.stereo += r.stereo_matches;
      counts.temporal += r.temporal_matches;
      counts.circular += r.circular_matches;
      t_us.push_back(r.t_us);
      poses_raw.push_back(T_raw_rect * r.T_world_rect * T_rect_raw);
      if (estimates_file) estimates_file->stream() << estimate_to_json(r).dump() << '\n';
    }
    records.clear();
  };

  const auto wall_start = std::chrono::steady_clock::now();
  io::ChunkCursor cursor(*seq.source, config.input.read_chunk_us, seq.window);
  StereoEventChunk chunk;
  while (cursor.next(&chunk)) {
    vo.process(chunk, &records);
    drain();
    if (progress != nullptr) progress->update(cursor.fraction_done(), vo.events_processed());
  }
  vo.finish(seq.window.end_us, &records);
  drain();
  if (progress != nullptr) progress->finish();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();

  const fs::path trajectory_path = output_dir / "trajectory.tum";
  io::write_tum(trajectory_path, t_us, poses_raw,
                {fmt::format("esvo-cli {} ({})", version(), git_describe()),
                 "pose: T_world_cam of the raw (unrectified) left event camera; world = that camera at the first "
                 "estimate",
                 "time: seconds on the sequence clock (" + time_base(seq.kind) + "), printed from integer microseconds",
                 "t tx ty tz qx qy qz qw"});
  if (estimates_file) estimates_file->commit();

  OrderedJson m;
  m["schema_version"] = 1;
  m["tool"] = {{"version", std::string(version())}, {"git", std::string(git_describe())}};
  m["config_hash"] = config_hash(resolved);
  m["seed"] = config.random_seed;
  m["input"] = {{"kind", kind_name(seq.kind)},
                {"path", seq.files.dir.string()},
                {"name", seq.name},
                {"window_us", {seq.window.begin_us, seq.window.end_us}},
                {"sensor", {info.sensor.width_px, info.sensor.height_px}},
                {"events_left", vo.events_left()},
                {"events_right", vo.events_right()}};
  m["counts"] = {{"estimates", summary.estimates},
                 {"ok", summary.ok},
                 {"held", summary.held},
                 {"failed", summary.failed},
                 {"corners", counts.corners},
                 {"stereo_matches", counts.stereo},
                 {"temporal_matches", counts.temporal},
                 {"circular_matches", counts.circular},
                 {"dropped_events", seq.source->counters().dropped_unsorted},
                 {"frames_before_anchor", vo.frames_before_anchor()},
                 {"frames_without_corners", vo.frames_without_corners()},
                 {"late_references", vo.late_references()}};

  // Evaluation against the reference (CLI > config > discovery), read back from the written file so
  // that `esvo-cli eval` on the outputs gives the same numbers.
  std::optional<DataError> evaluation_error;
  if (!config.evaluation.enabled) {
    m["evaluation"] = {{"skipped", "disabled (--no-eval or /evaluation/enabled)"}};
  } else if (seq.reference_path.empty()) {
    m["evaluation"] = {{"skipped", "no reference given or found"}};
  } else if (!summary.has_valid_pose()) {
    m["evaluation"] = {{"skipped", "no valid pose"}};
  } else {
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
      m["evaluation"] = eval::evaluation_to_json(result, json_info);
      const std::vector<TimeWindow> hovers = simulated_hover_intervals(seq.files.dir);
      if (!hovers.empty()) {
        OrderedJson list = OrderedJson::array();
        double max_drift = 0.0;
        for (const eval::StillDrift& d : eval::still_drift(t_us, poses_raw, hovers)) {
          list.push_back({{"t_us", {d.interval.begin_us, d.interval.end_us}}, {"poses", d.poses}, {"drift_m", d.drift_m}});
          max_drift = std::max(max_drift, d.drift_m);
        }
        m["evaluation"]["hover"] = {{"source", "sim.json"}, {"intervals", list}, {"max_drift_m", max_drift}};
      }
      summary.evaluated = true;
      summary.paper_t_pct = result.paper.t_pct;
      summary.paper_r_deg_per_m = result.paper.r_deg_per_m;
      summary.ate_trans_rmse_m = result.ate.trans.rmse;
      summary.path_ratio = result.path_length.ratio;
    } catch (const DataError& e) {
      m["evaluation"] = {{"error", e.what()}};
      evaluation_error.emplace(e.what());
    }
  }

  const double span_s = static_cast<double>(seq.window.duration_us()) * 1e-6;
  const double events = static_cast<double>(vo.events_processed());
  m["throughput"] = {{"events_per_s", wall_s > 0 ? events / wall_s : 0.0},
                     {"realtime_factor", wall_s > 0 ? span_s / wall_s : 0.0}};
  const auto& st = vo.stage_ns();
  const auto per_event = [&](Stage s) {
    return events > 0 ? static_cast<double>(st[static_cast<std::size_t>(s)]) / events : 0.0;
  };
  m["timing"] = {{"total_s", wall_s},
                 {"per_stage_ns_per_event",
                  {{"event_maps_arcstar", per_event(Stage::EventMapsArcStar)},
                   {"matching", per_event(Stage::Matching)},
                   {"pose", per_event(Stage::Pose)}}}};
  m["provenance"] = {{"host", hostname()}, {"date", utc_now()}};

  io::write_file_atomic(output_dir / "metrics.json", m.dump(2) + "\n");
  io::write_file_atomic(output_dir / "config.resolved.json", resolved);
  summary.realtime_factor = wall_s > 0 ? span_s / wall_s : 0.0;
  summary.events_per_s = wall_s > 0 ? events / wall_s : 0.0;
  if (evaluation_error) throw *evaluation_error;
  return summary;
}

}  // namespace esvo::pipeline
