#include "esvo/eval/report_json.hpp"

#include <cmath>

#include "esvo/common/version.hpp"

namespace esvo::eval {
namespace {

using Json = nlohmann::ordered_json;

Json num(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

double ns_to_s(std::int64_t t_ns) { return static_cast<double>(t_ns) * 1e-9; }

Json stats_json(const Stats& s) {
  Json j;
  j["rmse"] = num(s.rmse);
  j["mean"] = num(s.mean);
  j["median"] = num(s.median);
  j["std"] = num(s.std);
  j["min"] = num(s.min);
  j["max"] = num(s.max);
  j["num_samples"] = s.num_samples;
  return j;
}

Json array_of(const std::vector<double>& v) {
  Json a = Json::array();
  for (const double x : v) a.push_back(num(x));
  return a;
}

Json transform_json(const AlignmentTransform& A) {
  Json t;
  t["scale"] = num(A.scale);
  Json R = Json::array();
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) R.push_back(num(A.R_ref_est(i, k)));
  }
  t["R_ref_est"] = R;
  t["t_ref_est"] = Json::array({num(A.t_ref_est.x()), num(A.t_ref_est.y()), num(A.t_ref_est.z())});
  t["frames_used"] = A.frames_used;
  return t;
}

Json extrinsic_json(const EvaluationResult& r, const EvaluationJsonInfo& info) {
  Json x;
  x["given"] = r.ref_extrinsic_given;
  x["source"] = info.ref_extrinsic_source.empty() ? Json(nullptr) : Json(info.ref_extrinsic_source);
  Json T = Json::array();
  const Mat4 M = r.T_ref_cam.matrix();
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 4; ++k) T.push_back(num(M(i, k)));
  }
  x["T_ref_cam"] = T;
  return x;
}

Json span_json(const EvaluationResult& r) {
  Json s;
  s["start"] = r.start_ns ? num(ns_to_s(*r.start_ns)) : Json(nullptr);
  s["end"] = r.end_ns ? num(ns_to_s(*r.end_ns)) : Json(nullptr);
  s["first_matched"] = num(ns_to_s(r.span_first_ns));
  s["last_matched"] = num(ns_to_s(r.span_last_ns));
  s["duration"] = num(static_cast<double>(r.span_last_ns - r.span_first_ns) * 1e-9);
  return s;
}

Json ate_json(const AbsoluteError& ate) {
  Json a;
  a["trans_rmse_m"] = num(ate.trans.rmse);
  a["rot_rmse_deg"] = num(ate.rot.rmse);
  a["trans"] = stats_json(ate.trans);
  a["rot"] = stats_json(ate.rot);
  a["scale"] = stats_json(ate.scale);
  return a;
}

Json relative_json(const std::vector<RelativeError>& relative, bool include_samples) {
  Json rel;
  Json lengths = Json::array();
  Json per = Json::array();
  for (const RelativeError& x : relative) {
    lengths.push_back(num(x.length_m));
    Json p;
    p["length_m"] = num(x.length_m);
    p["num_samples"] = x.trans.num_samples;
    p["trans"] = stats_json(x.trans);
    p["trans_perc"] = stats_json(x.trans_perc);
    p["rot"] = stats_json(x.rot);
    p["rot_deg_per_m"] = stats_json(x.rot_deg_per_m);
    p["yaw"] = stats_json(x.yaw);
    p["gravity"] = stats_json(x.gravity);
    if (include_samples) {
      Json smp;
      smp["start_distance_m"] = array_of(x.start_distance_m);
      smp["trans_perc"] = array_of(x.trans_perc_values);
      smp["rot_deg_per_m"] = array_of(x.rot_deg_per_m_values);
      p["samples"] = smp;
    }
    per.push_back(p);
  }
  rel["lengths_m"] = lengths;
  rel["per_length"] = per;
  return rel;
}

Json paper_json(const PaperFigure& paper) {
  Json p;
  p["t_pct"] = num(paper.t_pct);
  p["r_deg_per_m"] = num(paper.r_deg_per_m);
  p["lengths_used"] = paper.lengths_used;
  return p;
}

Json rpe_json(const Rpe& rpe) {
  Json p;
  p["trans_cm_per_s"] = num(rpe.trans_cm_per_s);
  p["rot_deg_per_s"] = num(rpe.rot_deg_per_s);
  p["num_pairs"] = rpe.num_pairs;
  p["delta_s"] = num(rpe.delta_s);
  return p;
}

Json path_length_json(const PathLengths& path) {
  Json p;
  p["reference_m"] = num(path.reference_m);
  p["estimate_m"] = num(path.estimate_m);
  p["ratio"] = num(path.ratio);
  return p;
}

}  // namespace

Json evaluation_to_json(const EvaluationResult& r, const EvaluationJsonInfo& info) {
  Json e;
  e["alignment"] = std::string(config::enum_name(kAlignmentNames, r.alignment));
  e["alignment_frames"] = r.align_frames;
  e["alignment_source"] = info.alignment_source;
  e["alignment_transform"] = transform_json(r.transform);
  e["reference"] = info.reference;
  e["estimate"] = info.estimate;
  e["ref_extrinsic"] = extrinsic_json(r, info);
  e["reference_interpolated"] = r.reference_interpolated;
  e["max_diff_s"] = num(r.max_diff_s);
  e["span_s"] = span_json(r);
  e["estimate_poses"] = r.estimate_poses;
  e["reference_poses"] = r.reference_poses;
  e["associated_poses"] = r.matches.size();
  e["matched_poses"] = r.evaluated.size();
  e["reference_length_m"] = num(r.reference_length_m);
  e["ate"] = ate_json(r.ate);
  e["relative"] = relative_json(r.relative, info.include_samples);
  e["paper"] = paper_json(r.paper);
  e["rpe_1s"] = rpe_json(r.rpe);
  e["path_length"] = path_length_json(r.path_length);
  return e;
}

Json eval_metrics_document(const EvaluationResult& result, const EvaluationJsonInfo& info) {
  Json doc;
  doc["schema_version"] = 1;
  doc["tool"] = {{"version", std::string(version())}, {"git", std::string(git_describe())}};
  doc["evaluation"] = evaluation_to_json(result, info);
  return doc;
}

}  // namespace esvo::eval
