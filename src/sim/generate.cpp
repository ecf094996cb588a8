#include "esvo/sim/generate.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "esvo/common/error.hpp"
#include "esvo/common/version.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/json_visitors.hpp"
#include "esvo/io/trajectory_io.hpp"

namespace esvo::sim {

std::string format_name(OutputFormat f) { return f == OutputFormat::Dsec ? "dsec" : "mvsec"; }

OutputFormat parse_format(const std::string& s) {
  if (s == "mvsec") return OutputFormat::Mvsec;
  if (s == "dsec") return OutputFormat::Dsec;
  throw ConfigError("--format", {{"--format", "= \"" + s + "\": must be one of \"mvsec\", \"dsec\""}});
}

GenerateSummary generate_sequence(const GenerateRequest& req, ProgressSink* progress) {
  Simulator sim(req.options, req.seed);
  const std::string name = req.name.empty() ? req.preset : req.name;
  std::unique_ptr<SequenceWriter> writer =
      req.format == OutputFormat::Mvsec ? make_mvsec_writer(req.output_dir, name.empty() ? "sim" : name, sim.rig())
                                        : make_dsec_writer(req.output_dir, sim.rig(), sim.duration_us());
  GenerateSummary summary;
  summary.stats = sim.run(*writer, progress);
  summary.time_origin_us = writer->time_origin_us();

  const std::vector<std::int64_t> gt_t = ground_truth_times(req.options);
  std::vector<SE3> gt_poses;
  gt_poses.reserve(gt_t.size());
  for (std::int64_t t : gt_t) gt_poses.push_back(sim.trajectory().pose(t));
  writer->finish(gt_t, gt_poses);

  std::vector<std::int64_t> gt_abs;
  gt_abs.reserve(gt_t.size());
  for (std::int64_t t : gt_t) gt_abs.push_back(t + summary.time_origin_us);
  io::write_tum(req.output_dir / "groundtruth.tum", gt_abs, gt_poses,
                {"esvo-cli simulate: ground truth T_world_cam of the raw (unrectified) left event camera",
                 "time: absolute seconds of the sequence clock (" + format_name(req.format) + ")",
                 "preset: " + req.preset + ", seed: " + std::to_string(req.seed)});
  summary.path_length_m = path_length_m(gt_poses);
  // Peaks of the camera's speed and angular rate over the ground-truth times (analytic twist).
  double peak_speed = 0.0, peak_rate = 0.0;
  for (std::int64_t t : gt_t) {
    const Vec6 xi = sim.trajectory().twist(t);
    peak_speed = std::max(peak_speed, xi.head<3>().norm());
    peak_rate = std::max(peak_rate, xi.tail<3>().norm());
  }
  summary.gt_poses = gt_poses.size();
  for (const TimeWindow& w : sim.trajectory().hover_intervals()) {
    summary.hover_intervals_us.push_back({w.begin_us + summary.time_origin_us, w.end_us + summary.time_origin_us});
  }

  using config::OrderedJson;
  OrderedJson j = OrderedJson::object();
  j["schema_version"] = 1;
  j["tool"] = {{"version", std::string(version())}, {"git", std::string(git_describe())}};
  j["preset"] = req.preset;
  j["name"] = name;
  j["format"] = format_name(req.format);
  j["seed"] = req.seed;
  j["duration_s"] = req.options.duration_s;
  j["time"] = {{"origin_us", summary.time_origin_us},
               {"begin_us", summary.time_origin_us},
               {"end_us", summary.time_origin_us + sim.duration_us()}};
  j["options"] = config::struct_to_json(req.options);
  j["counts"] = {{"left", summary.stats.events_left}, {"right", summary.stats.events_right}};
  const double dur_s = static_cast<double>(sim.duration_us()) * 1e-6;
  j["event_rate_hz"] = {{"left", static_cast<double>(summary.stats.events_left) / dur_s},
                        {"right", static_cast<double>(summary.stats.events_right) / dur_s}};
  j["render"] = {{"steps", summary.stats.render_steps},
                 {"max_step_us", summary.stats.max_step_us},
                 {"pixel_renders", summary.stats.pixel_renders}};
  j["ground_truth"] = {{"file", "groundtruth.tum"},
                       {"poses", summary.gt_poses},
                       {"rate_hz", req.options.gt_rate_hz},
                       {"path_length_m", summary.path_length_m},
                       {"frame", "T_world_cam of the raw left event camera"}};
  j["motion"] = {{"mean_speed_mps", summary.path_length_m / dur_s},
                 {"peak_speed_mps", peak_speed},
                 {"peak_angular_rate_degps", peak_rate * 180.0 / 3.14159265358979323846}};
  OrderedJson hovers = OrderedJson::array();
  for (const TimeWindow& w : summary.hover_intervals_us) hovers.push_back({w.begin_us, w.end_us});
  j["hover_intervals_us"] = hovers;
  summary.sim_json = j.dump(2) + "\n";
  io::write_file_atomic(req.output_dir / "sim.json", summary.sim_json);
  return summary;
}

}  // namespace esvo::sim
