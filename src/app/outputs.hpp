#pragma once
// The schemas of the files `run` writes: one estimates.jsonl line per estimate, the trajectory.tum
// header, and metrics.json (README "Output formats").

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/io/input_config.hpp"
#include "esvo/pipeline/odometry.hpp"

namespace esvo::app {

using OrderedJson = nlohmann::ordered_json;

// One line of estimates.jsonl.
[[nodiscard]] OrderedJson estimate_json(const pipeline::EstimateRecord& record);

// The comment lines of trajectory.tum: tool, pose and time conventions, columns.
[[nodiscard]] std::vector<std::string> trajectory_header(io::DatasetKind kind);

// Totals over the estimates of a run.
struct EstimateTally {
  std::uint64_t estimates = 0, ok = 0, held = 0, failed = 0;
  std::uint64_t corners = 0, stereo = 0, temporal = 0, circular = 0;  // features and matches, summed
  void add(const pipeline::EstimateRecord& record);
};

// Everything metrics.json reports about a run, gathered by run_sequence.
struct RunMetrics {
  std::string resolved_config;  // config.resolved.json's text
  std::string hashed_config;    // what config_hash hashes: the resolved config with pipeline.threads at its default
  int threads = 1;              // threads the run used (timing section)
  std::uint64_t seed = 0;
  io::DatasetKind kind = io::DatasetKind::Auto;
  std::string path, name;
  TimeWindow window;
  int width_px = 0, height_px = 0;
  std::uint64_t events_left = 0, events_right = 0;
  EstimateTally tally;
  std::uint64_t dropped_events = 0;
  std::uint64_t frames_before_anchor = 0, frames_without_corners = 0, late_references = 0;
  // Intervals whose motion was recovered, bridged, interpolated, extrapolated or lost, and unmeasured
  // ones in sensor noise (pipeline::Recovery).
  std::uint64_t intervals_recovered = 0, intervals_bridged = 0, intervals_interpolated = 0, intervals_extrapolated = 0,
                intervals_lost = 0, intervals_quiet = 0;
  OrderedJson evaluation;  // eval::evaluation_to_json (+ hover), or {"skipped": ...} / {"error": ...}
  double wall_s = 0.0;     // wall-clock time of the odometry loop
  std::array<std::int64_t, pipeline::kNumStages> stage_ns{};
};

// metrics.json: schema_version, tool, config_hash, seed, input, counts, evaluation, throughput,
// timing and provenance (host, date), in that order.
[[nodiscard]] OrderedJson metrics_json(const RunMetrics& metrics);

// Real-time factor (window duration / wall time) and events per second of a run; 0 without wall time.
[[nodiscard]] double realtime_factor(const TimeWindow& window, double wall_s) noexcept;
[[nodiscard]] double events_per_second(std::uint64_t events, double wall_s) noexcept;

}  // namespace esvo::app
