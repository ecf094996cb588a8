#pragma once
// JSON serialisation of an EvaluationResult: the `evaluation` object of metrics.json
// (README "Output formats"). Keys are in a fixed order (nlohmann::ordered_json); doubles are printed
// round-trip by nlohmann's dump(); NaN and ±inf (rpg's scale quirk, undefined ratios) become null.
//
// Layout:
//   alignment ("se3"|"sim3"|"posyaw"|"none"), alignment_frames, alignment_source,
//   alignment_transform {scale, R_ref_est (9, row-major), t_ref_est (3), frames_used},
//   reference, estimate, ref_extrinsic {given, source, T_ref_cam (16, row-major)},
//   reference_interpolated, max_diff_s,
//   span_s {start, end (bounds applied, null = open), first_matched, last_matched, duration},
//   estimate_poses, reference_poses, associated_poses, matched_poses, reference_length_m,
//   ate {trans_rmse_m, rot_rmse_deg, trans{stats}, rot{stats}, scale{stats}},
//   relative {lengths_m [...], per_length [{length_m, num_samples, trans, trans_perc, rot,
//             rot_deg_per_m, yaw, gravity (each {rmse, mean, median, std, min, max, num_samples}),
//             samples {start_distance_m, trans_perc, rot_deg_per_m} only with include_samples}]},
//   paper {t_pct, r_deg_per_m, lengths_used},
//   rpe_1s {trans_cm_per_s, rot_deg_per_s, num_pairs, delta_s},
//   path_length {reference_m, estimate_m, ratio}

#include <nlohmann/json.hpp>
#include <string>

#include "esvo/eval/evaluate.hpp"

namespace esvo::eval {

struct EvaluationJsonInfo {
  std::string reference;             // path (or description) of the reference
  std::string estimate;              // path of the estimate ("" inside `run`: its own trajectory)
  std::string ref_extrinsic_source;  // file the extrinsic came from, "" if none/identity
  std::string alignment_source;      // e.g. "--align", "config", "eval_cfg.yaml", "rpg default (no eval_cfg.yaml)"
  bool include_samples = false;      // per-sample relative errors (for plots; large)
};

[[nodiscard]] nlohmann::ordered_json evaluation_to_json(const EvaluationResult& result, const EvaluationJsonInfo& info);

// The file `eval --output` writes: {schema_version, tool {version, git}, evaluation {...}}.
[[nodiscard]] nlohmann::ordered_json eval_metrics_document(const EvaluationResult& result,
                                                           const EvaluationJsonInfo& info);

}  // namespace esvo::eval
