#include "esvo/eval/inputs.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>

#include "esvo/common/error.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::eval {
namespace fs = std::filesystem;
namespace {

YAML::Node load_yaml(const fs::path& path) {
  try {
    return YAML::Load(io::read_file(path));
  } catch (const YAML::Exception& e) {
    throw ConfigError(path.string(), {{"", fmt::format("not valid YAML: {}", e.what())}});
  }
}

std::int64_t yaml_seconds_ns(const YAML::Node& node, const fs::path& file, const std::string& key) {
  if (!node.IsScalar()) throw ConfigError(file.string(), {{"/" + key, "expected a number of seconds"}});
  const std::string text = node.Scalar();
  if (auto ns = parse_seconds_to_ns(text)) return *ns;
  double v = 0.0;
  const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || !std::isfinite(v)) {
    throw ConfigError(file.string(), {{"/" + key, fmt::format("= '{}': expected a number of seconds", text)}});
  }
  return static_cast<std::int64_t>(std::llround(v * 1e9));
}

}  // namespace

RpgDirInput load_rpg_dir(const fs::path& dir) {
  if (!fs::is_directory(dir))
    throw IoError(fmt::format("{}: not a directory (expected an rpg results folder)", dir.string()));
  RpgDirInput in;
  in.estimate_path = dir / "stamped_traj_estimate.txt";
  in.reference_path = dir / "stamped_groundtruth.txt";
  for (const auto& p : {in.estimate_path, in.reference_path}) {
    if (!fs::exists(p))
      throw IoError(fmt::format(
          "{}: missing (an rpg folder needs stamped_traj_estimate.txt and stamped_groundtruth.txt)", p.string()));
  }
  in.estimate = io::read_tum(in.estimate_path);
  in.reference = io::read_tum(in.reference_path);

  EvalOptions& o = in.options;
  o.alignment = Alignment::Sim3;  // rpg's default when eval_cfg.yaml is absent
  o.align_frames = -1;
  o.crop_to_estimate_span = false;
  o.interpolate_reference = false;
  in.alignment_source = "rpg default (no eval_cfg.yaml)";

  const fs::path cfg = dir / "eval_cfg.yaml";
  if (fs::exists(cfg)) {
    const YAML::Node y = load_yaml(cfg);
    if (!y.IsMap() || !y["align_type"]) throw ConfigError(cfg.string(), {{"/align_type", "missing"}});
    const std::string type = y["align_type"].as<std::string>();
    bool found = false;
    for (const auto& [name, value] : kAlignmentNames) {
      if (type == name) {
        o.alignment = value;
        found = true;
      }
    }
    if (!found) {
      throw ConfigError(cfg.string(),
                        {{"/align_type", fmt::format("= '{}': expected se3, sim3, posyaw or none", type)}});
    }
    if (y["align_num_frames"]) {
      try {
        o.align_frames = y["align_num_frames"].as<int>();
      } catch (const YAML::Exception&) {
        throw ConfigError(cfg.string(), {{"/align_num_frames", "expected an integer (-1 = all)"}});
      }
    }
    in.alignment_source = "eval_cfg.yaml";
  }
  const fs::path se = dir / "start_end_time.yaml";
  if (fs::exists(se)) {
    const YAML::Node y = load_yaml(se);
    if (y.IsMap()) {
      if (y["start_time_sec"]) o.start_ns = yaml_seconds_ns(y["start_time_sec"], se, "start_time_sec");
      if (y["end_time_sec"]) o.end_ns = yaml_seconds_ns(y["end_time_sec"], se, "end_time_sec");
    }
    in.has_start_end_time = true;
  }
  return in;
}

}  // namespace esvo::eval
