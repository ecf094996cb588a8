#pragma once
// run_sequence: reader -> odometry core -> writers -> evaluation, for `esvo-cli run`.
// Writes into `output_dir` (which the caller has checked/created): trajectory.tum, estimates.jsonl,
// metrics.json, config.resolved.json, each atomically (README "Output formats").

#include <cstdint>
#include <filesystem>

#include "esvo/app/debug_frames.hpp"
#include "esvo/common/progress.hpp"
#include "esvo/config/run_config.hpp"

namespace esvo::app {

struct RunSummary {
  std::uint64_t estimates = 0;
  std::uint64_t ok = 0;
  std::uint64_t held = 0;
  std::uint64_t failed = 0;
  bool evaluated = false;
  double paper_t_pct = 0.0;  // valid when evaluated
  double paper_r_deg_per_m = 0.0;
  double ate_trans_rmse_m = 0.0;
  double path_ratio = 0.0;       // estimate / reference path length
  double realtime_factor = 0.0;  // wall clock: sequence duration / run time
  double events_per_s = 0.0;
  std::uint64_t debug_frames = 0;  // PNGs written into <output>/debug_frames (run --debug-frames)
  [[nodiscard]] bool has_valid_pose() const noexcept { return ok > 0; }
};

// `debug_frames` (optional): also a picture of each chosen estimate in <output_dir>/debug_frames/.
// Throws ConfigError / IoError / DataError for bad configuration or input.
[[nodiscard]] RunSummary run_sequence(const config::RunConfig& config, const std::filesystem::path& output_dir,
                                      ProgressSink* progress, const DebugFrameSpec* debug_frames = nullptr);

}  // namespace esvo::app
