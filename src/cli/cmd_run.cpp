#include <fmt/format.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "cli/progress_bar.hpp"
#include "esvo/app/run.hpp"
#include "esvo/common/error.hpp"
#include "esvo/config/run_config_json.hpp"

namespace esvo::cli {
namespace fs = std::filesystem;

namespace {

struct RunOptions {
  std::string config;
  std::string output;
  std::string input;
  std::string reference;
  std::string ref_extrinsic;
  bool no_eval = false;
  std::vector<std::string> overrides;
  std::optional<std::uint64_t> seed;
  std::optional<int> threads;
  bool force = false;
  std::optional<std::string> debug_frames;
};

// Refuses a non-empty output directory unless --force; creates it otherwise. Returns whether it
// created the directory.
bool prepare_output_dir(const fs::path& dir, bool force) {
  std::error_code ec;
  const bool existed = fs::exists(dir, ec);
  if (existed) {
    if (!fs::is_directory(dir, ec)) {
      throw ConfigError("--output", {{"--output", fmt::format("{} exists and is not a directory", dir.string())}});
    }
    if (!force && !fs::is_empty(dir, ec)) {
      throw ConfigError(
          "--output",
          {{"--output", fmt::format("{} is not empty (use --force to overwrite its outputs)", dir.string())}});
    }
  }
  fs::create_directories(dir, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create output directory ({})", dir.string(), ec.message()));
  return !existed;
}

}  // namespace

Action setup_run(CLI::App& app, const GlobalOptions& global) {
  describe(app,
           "Run the odometry on one sequence: read events, estimate T_world_cam of the raw left event camera, "
           "write trajectory.tum, estimates.jsonl, metrics.json and config.resolved.json into --output, and "
           "evaluate against a reference when one is given or found (unless --no-eval).",
           "esvo-cli run --config configs/mvsec_indoor_flying.json --input data/indoor_flying1 --output out/if1");
  auto opt = std::make_shared<RunOptions>();
  app.add_option("--config,-c", opt->config, "Run config (JSON)")->required()->check(CLI::ExistingFile);
  app.add_option("--output,-o", opt->output, "Output directory (must be empty unless --force)")->required();
  app.add_option("--input,-i", opt->input, "Sequence directory or file; overrides /input/path");
  app.add_option("--reference", opt->reference,
                 "Reference trajectory (TUM or MVSEC *_gt.hdf5); overrides /input/reference");
  app.add_option("--ref-extrinsic", opt->ref_extrinsic,
                 "T_ref_cam: 4x4 text file or calib:T_10; overrides /input/ref_extrinsic");
  app.add_flag("--no-eval", opt->no_eval, "Do not evaluate, even when a reference is found");
  app.add_option("--set", opt->overrides, "Override a config field: /json/pointer=value (repeatable)");
  app.add_option("--seed", opt->seed, "Random seed; overrides /random_seed");
  app.add_option("--threads", opt->threads,
                 "Threads (0: the machine's cores, 1: single-threaded; same outputs); overrides /pipeline/threads")
      ->check(CLI::Range(0, 256));
  app.add_flag("--force", opt->force, "Write into a non-empty output directory");
  app.add_option(
      "--debug-frames", opt->debug_frames,
      "Also write a PNG of each chosen estimate into <output>/debug_frames/: estimate indices (0-based "
      "lines of estimates.jsonl) and ranges, and/or `failed`, comma-separated (e.g. 12,40-45 or failed,100)");
  return [opt, &global] {
    std::vector<std::string> overrides = opt->overrides;
    config::RunConfig cfg = config::load_run_config(opt->config, overrides);
    // CLI flags take precedence over the config (README "Input precedence").
    if (!opt->input.empty()) cfg.input.path = opt->input;
    if (!opt->reference.empty()) cfg.input.reference = opt->reference;
    if (!opt->ref_extrinsic.empty()) cfg.input.ref_extrinsic = opt->ref_extrinsic;
    if (opt->no_eval) cfg.evaluation.enabled = false;
    if (opt->seed) cfg.random_seed = *opt->seed;
    std::optional<app::DebugFrameSpec> debug_frames;
    if (opt->debug_frames) debug_frames = app::parse_debug_frame_spec(*opt->debug_frames);
    if (opt->threads) cfg.pipeline.threads = *opt->threads;
    const bool created = prepare_output_dir(opt->output, opt->force);

    ProgressBar bar("run", "ev", global.quiet);
    app::RunSummary summary;
    try {
      summary = app::run_sequence(cfg, opt->output, &bar, debug_frames ? &*debug_frames : nullptr);
    } catch (...) {
      // A run that fails before writing anything (e.g. a missing input) leaves no empty directory
      // behind it; outputs are written atomically, so nothing else can be half there.
      std::error_code ec;
      if (created && fs::is_empty(opt->output, ec)) fs::remove(opt->output, ec);
      throw;
    }
    bar.finish();
    if (!global.quiet) {
      std::cout << fmt::format("{:<34} {}\n", "output", opt->output);
      std::cout << fmt::format("{:<34} {} ({} ok, {} held, {} failed)\n", "estimates", summary.estimates, summary.ok,
                               summary.held, summary.failed);
      std::cout << fmt::format("{:<34} {:.2f} M events/s, {:.2f}x real time\n", "throughput",
                               summary.events_per_s / 1e6, summary.realtime_factor);
      if (debug_frames) {
        std::cout << fmt::format("{:<34} {} in {}\n", "debug frames", summary.debug_frames,
                                 (fs::path(opt->output) / "debug_frames").string());
      }
      if (summary.evaluated) {
        std::cout << fmt::format("{:<34} {:.3f}\n", "relative translation error [%]", summary.paper_t_pct);
        std::cout << fmt::format("{:<34} {:.4f}\n", "relative rotation error [deg/m]", summary.paper_r_deg_per_m);
        std::cout << fmt::format("{:<34} {:.4f}\n", "ATE translation RMSE (se3) [m]", summary.ate_trans_rmse_m);
        std::cout << fmt::format("{:<34} {:.4f}\n", "path length estimate/reference", summary.path_ratio);
      } else {
        std::cout << fmt::format("{:<34} {}\n", "evaluation", "none (see metrics.json)");
      }
    }
    if (!summary.has_valid_pose()) {
      std::cerr << "esvo-cli run: the run finished without a valid pose\n";
      return kExitNoPose;
    }
    return kExitOk;
  };
}

}  // namespace esvo::cli
