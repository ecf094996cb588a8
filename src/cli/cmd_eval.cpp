// esvo-cli eval: compare an estimated trajectory with a reference, as rpg_trajectory_evaluation and
// TUM evaluate_rpe would (see include/esvo/eval/evaluate.hpp for every definition).
#include <fmt/format.h>

#include <iostream>
#include <memory>

#include "cli/commands.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/eval/evaluate.hpp"
#include "esvo/eval/inputs.hpp"
#include "esvo/eval/report_json.hpp"
#include "esvo/eval/report_text.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/reference.hpp"

namespace esvo::cli {
namespace {

struct EvalCliOptions {
  std::string estimate, reference, rpg_dir;
  std::string align = "se3";
  int align_frames = -1;
  std::string start, end;
  double max_diff_s = 0.02;
  std::string ref_extrinsic, calibration, aligned_output, output;
  bool interpolate_reference = false;
  bool no_crop = false;
  bool samples = false;
  std::vector<double> lengths;
};

// What is evaluated, how, and the title of the printed table.
struct EvalJob {
  io::Trajectory estimate, reference;
  eval::EvalOptions options;
  eval::EvaluationJsonInfo info;
  std::string title;
};

// An rpg results folder: its files and its options (eval_cfg.yaml, start_end_time.yaml).
EvalJob rpg_dir_job(const EvalCliOptions& opt) {
  eval::RpgDirInput in = eval::load_rpg_dir(opt.rpg_dir);
  EvalJob job;
  job.estimate = std::move(in.estimate);
  job.reference = std::move(in.reference);
  job.options = in.options;
  job.info.estimate = in.estimate_path.string();
  job.info.reference = in.reference_path.string();
  job.info.alignment_source = in.alignment_source;
  job.title = fmt::format("rpg folder {} ({}{})", opt.rpg_dir, in.alignment_source,
                          in.has_start_end_time ? ", start_end_time.yaml" : "");
  return job;
}

// --estimate / --reference files with the options of the command line.
EvalJob files_job(const EvalCliOptions& opt, bool align_given) {
  EvalJob job;
  for (const auto& [name, value] : eval::kAlignmentNames) {
    if (opt.align == name) job.options.alignment = value;
  }
  job.options.align_frames = opt.align_frames;
  job.options.max_diff_s = opt.max_diff_s;
  job.options.interpolate_reference = opt.interpolate_reference;
  job.options.crop_to_estimate_span = !opt.no_crop;
  job.options.relative_lengths_m = opt.lengths;
  const auto parse_time = [](const std::string& text, const char* flag) {
    const auto ns = parse_seconds_to_ns(text);
    if (!ns) throw ConfigError("command line", {{flag, fmt::format("= '{}': expected seconds", text)}});
    return *ns;
  };
  if (!opt.start.empty()) job.options.start_ns = parse_time(opt.start, "--start");
  if (!opt.end.empty()) job.options.end_ns = parse_time(opt.end, "--end");
  if (!opt.ref_extrinsic.empty()) {
    job.options.T_ref_cam = io::load_ref_extrinsic(opt.ref_extrinsic, opt.calibration);
    job.info.ref_extrinsic_source = opt.ref_extrinsic;
  }
  job.estimate = io::read_tum(opt.estimate);
  job.reference = io::load_reference(opt.reference);  // TUM text or MVSEC *_gt.hdf5
  job.info.estimate = opt.estimate;
  job.info.reference = opt.reference;
  job.info.alignment_source = align_given ? "--align" : "default (se3)";
  job.title = fmt::format("{} vs {}", opt.estimate, opt.reference);
  return job;
}

}  // namespace

Action setup_eval(CLI::App& app, const GlobalOptions& global) {
  describe(app,
           "Evaluate an estimated trajectory against a reference: rpg_trajectory_evaluation's association, "
           "alignment, ATE and relative errors (10..50 % of the reference path), the paper's figure (mean RMSE "
           "t % and R deg/m), TUM's RPE over 1 s, and path lengths. By default the reference is cropped to the "
           "estimate's time span and aligned with se3. --rpg-dir reads an rpg results folder and reproduces "
           "rpg exactly (sim3 when eval_cfg.yaml is absent, no cropping).",
           "esvo-cli eval --estimate out/trajectory.tum --reference groundtruth.tum --output out/eval.json");
  auto opt = std::make_shared<EvalCliOptions>();
  app.add_option("--estimate,-e", opt->estimate, "Estimated trajectory (TUM: t tx ty tz qx qy qz qw)");
  app.add_option("--reference,-r", opt->reference, "Reference trajectory (TUM, or MVSEC *_gt.hdf5)");
  app.add_option("--rpg-dir", opt->rpg_dir,
                 "rpg_trajectory_evaluation folder (stamped_traj_estimate.txt, stamped_groundtruth.txt, "
                 "eval_cfg.yaml, start_end_time.yaml)");
  auto* align = app.add_option("--align", opt->align, "Alignment: se3, sim3, posyaw, none")
                    ->check(CLI::IsMember({"se3", "sim3", "posyaw", "none"}))
                    ->capture_default_str();
  auto* frames = app.add_option("--align-frames", opt->align_frames, "Matched poses used for the alignment; -1 = all")
                     ->capture_default_str();
  auto* start = app.add_option("--start", opt->start, "Evaluate from this absolute time [s] (reference time)");
  auto* end = app.add_option("--end", opt->end, "Evaluate up to this absolute time [s] (reference time)");
  auto* max_diff = app.add_option("--max-diff", opt->max_diff_s, "Association tolerance [s]")->capture_default_str();
  auto* extr = app.add_option("--ref-extrinsic", opt->ref_extrinsic,
                              "T_ref_cam: a 4x4 row-major text file (# comments) or calib:T_10 (with --calibration); "
                              "the estimate T_world_cam is compared as T_world_cam * T_ref_cam^-1");
  app.add_option("--calibration", opt->calibration, "DSEC cam_to_cam.yaml for --ref-extrinsic calib:T_10");
  app.add_option("--aligned-output", opt->aligned_output, "Write the aligned estimate here (TUM)");
  auto* interp = app.add_flag("--interpolate-reference", opt->interpolate_reference,
                              "Interpolate the reference at the estimate's times (low-rate references)");
  auto* nocrop = app.add_flag("--no-crop", opt->no_crop, "Do not crop the reference to the estimate's time span");
  auto* lengths =
      app.add_option("--lengths", opt->lengths, "Sub-trajectory lengths [m] instead of 10..50 % of the path")
          ->delimiter(',');
  app.add_flag("--samples", opt->samples, "Include per-sample relative errors in the JSON (for plots)");
  app.add_option("--output,-o", opt->output, "Write the metrics as JSON here (atomically)");

  const bool* quiet = &global.quiet;
  return [opt, quiet, align, frames, start, end, max_diff, extr, interp, nocrop, lengths] {
    EvalJob job;
    if (!opt->rpg_dir.empty()) {
      if (!opt->estimate.empty() || !opt->reference.empty()) {
        std::cerr << "esvo-cli eval: --rpg-dir cannot be combined with --estimate/--reference\n";
        return kExitUsage;
      }
      for (const CLI::Option* o : {align, frames, start, end, max_diff, extr, interp, nocrop, lengths}) {
        if (o->count() > 0) {
          std::cerr << fmt::format(
              "esvo-cli eval: {} cannot be combined with --rpg-dir (rpg's options come from eval_cfg.yaml and "
              "start_end_time.yaml)\n",
              o->get_name());
          return kExitUsage;
        }
      }
      job = rpg_dir_job(*opt);
    } else {
      if (opt->estimate.empty() || opt->reference.empty()) {
        std::cerr << "esvo-cli eval: give --estimate and --reference, or --rpg-dir (see --help)\n";
        return kExitUsage;
      }
      job = files_job(*opt, align->count() > 0);
    }
    job.info.include_samples = opt->samples;

    const eval::EvaluationResult result = eval::evaluate(job.estimate, job.reference, job.options);
    if (!*quiet) std::cout << eval::format_evaluation_table(result, job.title);
    if (!opt->aligned_output.empty()) eval::write_aligned_tum(opt->aligned_output, result);
    if (!opt->output.empty()) {
      io::write_file_atomic(opt->output, eval::eval_metrics_document(result, job.info).dump(2) + "\n");
    }
    return kExitOk;
  };
}

}  // namespace esvo::cli
