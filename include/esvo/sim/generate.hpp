#pragma once
// One call that simulates a sequence and writes it in a dataset layout, plus groundtruth.tum and
// sim.json (README "Output formats"). This is what `esvo-cli simulate` and the test-sequence cache use.
//
// sim.json (keys stable): schema_version, tool {version, git}, preset, name, format, seed, duration_s,
// time {origin_us, begin_us, end_us}, options {scene, trajectory, rig, events, duration_s, gt_rate_hz},
// counts {left, right}, event_rate_hz {left, right}, render {steps, max_step_us},
// ground_truth {file, poses, rate_hz, path_length_m, frame}, motion {mean_speed_mps, peak_speed_mps,
// peak_angular_rate_degps} (over the ground-truth times), hover_intervals_us [[t0, t1], ...] (absolute).

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "esvo/common/progress.hpp"
#include "esvo/sim/options.hpp"
#include "esvo/sim/simulator.hpp"
#include "esvo/sim/writers.hpp"

namespace esvo::sim {

struct GenerateRequest {
  std::string preset;  // recorded in sim.json
  SimOptions options;
  std::uint64_t seed = 0;
  OutputFormat format = OutputFormat::Mvsec;
  std::string name;                  // MVSEC file prefix; default: the preset's name
  std::filesystem::path output_dir;  // must exist
};

struct GenerateSummary {
  SimStats stats;
  std::int64_t time_origin_us = 0;  // absolute µs of simulated time 0
  double path_length_m = 0.0;       // over the written GT poses
  std::size_t gt_poses = 0;
  std::vector<TimeWindow> hover_intervals_us;  // absolute
  std::string sim_json;                        // the content written to sim.json
};

[[nodiscard]] GenerateSummary generate_sequence(const GenerateRequest& request, ProgressSink* progress = nullptr);

[[nodiscard]] std::string format_name(OutputFormat f);
// "mvsec" | "dsec"; throws ConfigError otherwise.
[[nodiscard]] OutputFormat parse_format(const std::string& s);

}  // namespace esvo::sim
