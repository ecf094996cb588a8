#pragma once
// Input helper of the evaluation: an rpg_trajectory_evaluation results folder. (The --ref-extrinsic
// matrix is read by io::load_ref_extrinsic, esvo/io/reference.hpp.)

#include <filesystem>
#include <string>

#include "esvo/eval/evaluate.hpp"

namespace esvo::eval {

// An rpg_trajectory_evaluation folder: stamped_traj_estimate.txt, stamped_groundtruth.txt, and when
// present eval_cfg.yaml (align_type, align_num_frames) and start_end_time.yaml (start_time_sec,
// end_time_sec). As rpg: sim3 over all frames when eval_cfg.yaml is absent; never cropped to the
// estimate's span and never interpolated; default association (0.02 s) and lengths (10..50 %).
struct RpgDirInput {
  io::Trajectory estimate;
  io::Trajectory reference;
  EvalOptions options;
  std::filesystem::path estimate_path, reference_path;
  std::string alignment_source;  // "eval_cfg.yaml" or "rpg default (no eval_cfg.yaml)"
  bool has_start_end_time = false;
};

// Throws IoError (missing/unreadable files), DataError (malformed trajectories) or ConfigError
// (malformed or unsupported YAML values, naming the file and key).
[[nodiscard]] RpgDirInput load_rpg_dir(const std::filesystem::path& dir);

}  // namespace esvo::eval
