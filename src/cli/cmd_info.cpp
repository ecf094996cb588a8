// esvo-cli info PATH...: what a sequence contains (sensor, events, span, rates, polarity, calibration,
// reference), read through the same open_sequence the run command uses.
#include <fmt/format.h>

#include <algorithm>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "esvo/common/time.hpp"
#include "esvo/io/input_config.hpp"
#include "esvo/io/reference.hpp"
#include "esvo/io/sequence.hpp"

namespace esvo::cli {
namespace {

struct InfoOptions {
  std::vector<std::string> paths;
  bool json = false;
  bool drop_unsorted = false;
  std::string calibration;
};

struct CameraStats {
  std::uint64_t events = 0;
  std::uint64_t positive = 0;
  std::vector<double> rates;  // events/s per full 1 s bin
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json rate_json(const CameraStats& s) {
  if (s.rates.empty()) return nullptr;
  return {{"min", *std::min_element(s.rates.begin(), s.rates.end())},
          {"median", median(s.rates)},
          {"max", *std::max_element(s.rates.begin(), s.rates.end())}};
}

std::string dataset_name(io::DatasetKind k) { return std::string(config::enum_name(io::kDatasetKindNames, k)); }

nlohmann::json describe_sequence(const std::string& path, const InfoOptions& opt) {
  io::InputConfig cfg;
  cfg.path = path;
  cfg.calibration = opt.calibration;
  cfg.unsorted_policy = opt.drop_unsorted ? io::UnsortedPolicy::Drop : io::UnsortedPolicy::Error;
  io::OpenedSequence seq = io::open_sequence(cfg);
  const io::SequenceInfo& info = seq.source->info();

  // One pass over the whole span in 1 s windows; rates over full bins only (a shorter last bin is
  // used only when it is the only one).
  constexpr std::int64_t kBinUs = kUsPerSecond;
  CameraStats left, right;
  io::ChunkCursor cursor(*seq.source, kBinUs, seq.window);
  StereoEventChunk chunk;
  while (cursor.next(&chunk)) {
    const double dur_s = static_cast<double>(chunk.window.duration_us()) / 1e6;
    const bool full = chunk.window.duration_us() == kBinUs || seq.window.duration_us() < kBinUs;
    for (auto [cam, stats] : {std::pair{&chunk.left, &left}, std::pair{&chunk.right, &right}}) {
      stats->events += cam->size();
      stats->positive += static_cast<std::uint64_t>(std::count(cam->polarity.begin(), cam->polarity.end(), 1));
      if (full && dur_s > 0) stats->rates.push_back(static_cast<double>(cam->size()) / dur_s);
    }
  }

  nlohmann::json j;
  j["path"] = path;
  j["name"] = seq.name;
  j["dataset"] = dataset_name(seq.kind);
  j["sensor"] = {{"width_px", info.sensor.width_px}, {"height_px", info.sensor.height_px}};
  j["events"] = {{"left", left.events}, {"right", right.events}};
  j["span"] = {{"begin_s", format_us_as_seconds(seq.window.begin_us)},
               {"end_s", format_us_as_seconds(seq.window.end_us)},
               {"duration_s", static_cast<double>(seq.window.duration_us()) / 1e6}};
  j["event_rate_per_s"] = {{"left", rate_json(left)}, {"right", rate_json(right)}, {"bin_s", 1.0}};
  auto frac = [](const CameraStats& s) -> nlohmann::json {
    if (s.events == 0) return nullptr;
    return static_cast<double>(s.positive) / static_cast<double>(s.events);
  };
  j["positive_fraction"] = {{"left", frac(left)}, {"right", frac(right)}};
  j["dropped_unsorted"] = seq.source->counters().dropped_unsorted;
  const StereoRig& rig = seq.rig;
  j["calibration"] = {{"path", seq.calibration_path.string()},
                      {"focal_px", rig.K_rect.fx},
                      {"baseline_m", rig.baseline_m},
                      {"focal_baseline_px_m", rig.focal_baseline_px_m()},
                      {"distortion", std::string(distortion_name(rig.left.distortion()))},
                      {"rectified_size", {rig.rect_size.width_px, rig.rect_size.height_px}}};
  if (seq.reference_path.empty()) {
    j["reference"] = nullptr;
  } else {
    const io::Trajectory ref = io::load_reference(seq.reference_path);
    auto ns_to_s = [](std::int64_t ns) { return fmt::format("{}.{:09d}", ns / 1'000'000'000, ns % 1'000'000'000); };
    j["reference"] = {{"path", seq.reference_path.string()},
                      {"poses", ref.size()},
                      {"begin_s", ns_to_s(ref.t_ns.front())},
                      {"end_s", ns_to_s(ref.t_ns.back())},
                      {"duration_s", static_cast<double>(ref.t_ns.back() - ref.t_ns.front()) / 1e9},
                      {"path_length_m", io::path_length_m(ref)}};
  }
  return j;
}

void print_text(const nlohmann::json& j) {
  auto rate = [](const nlohmann::json& r) {
    if (r.is_null()) return std::string("n/a");
    return fmt::format("{:.0f} / {:.0f} / {:.0f}", r["min"].get<double>(), r["median"].get<double>(),
                       r["max"].get<double>());
  };
  auto pct = [](const nlohmann::json& f) {
    return f.is_null() ? std::string("n/a") : fmt::format("{:.1f} %", 100.0 * f.get<double>());
  };
  std::cout << fmt::format("{} ({}: {})\n", j["name"].get<std::string>(), j["dataset"].get<std::string>(),
                           j["path"].get<std::string>());
  std::cout << fmt::format("  sensor           {} x {} px\n", j["sensor"]["width_px"].get<int>(),
                           j["sensor"]["height_px"].get<int>());
  std::cout << fmt::format("  events           left {}, right {}\n", j["events"]["left"].get<std::uint64_t>(),
                           j["events"]["right"].get<std::uint64_t>());
  std::cout << fmt::format("  time span        [{}, {}) s, {:.3f} s\n", j["span"]["begin_s"].get<std::string>(),
                           j["span"]["end_s"].get<std::string>(), j["span"]["duration_s"].get<double>());
  std::cout << fmt::format("  event rate /s    left {}, right {} (min / median / max over 1 s bins)\n",
                           rate(j["event_rate_per_s"]["left"]), rate(j["event_rate_per_s"]["right"]));
  std::cout << fmt::format("  positive         left {}, right {}\n", pct(j["positive_fraction"]["left"]),
                           pct(j["positive_fraction"]["right"]));
  if (j["dropped_unsorted"].get<std::uint64_t>() > 0) {
    std::cout << fmt::format("  dropped          {} events with decreasing timestamps\n",
                             j["dropped_unsorted"].get<std::uint64_t>());
  }
  const auto& c = j["calibration"];
  std::cout << fmt::format(
      "  calibration      {}\n                   f {:.3f} px, baseline {:.4f} m, f*b {:.3f} px*m, "
      "distortion {}\n",
      c["path"].get<std::string>(), c["focal_px"].get<double>(), c["baseline_m"].get<double>(),
      c["focal_baseline_px_m"].get<double>(), c["distortion"].get<std::string>());
  const auto& r = j["reference"];
  if (r.is_null()) {
    std::cout << "  reference        none\n";
  } else {
    std::cout << fmt::format(
        "  reference        {}\n                   {} poses, [{}, {}] s, {:.3f} s, path {:.3f} m\n",
        r["path"].get<std::string>(), r["poses"].get<std::size_t>(), r["begin_s"].get<std::string>(),
        r["end_s"].get<std::string>(), r["duration_s"].get<double>(), r["path_length_m"].get<double>());
  }
}

}  // namespace

Action setup_info(CLI::App& app, const GlobalOptions& /*global*/) {
  describe(app,
           "Describe sequences (an MVSEC or DSEC sequence directory, or an MVSEC *_data.hdf5): sensor size, events "
           "per camera, time span, event rate (min/median/max over 1 s bins), polarity balance, calibration "
           "(rectified focal length, baseline, f*b, distortion model) and the reference (span, path length). "
           "Reads every event once.",
           "esvo-cli info data/indoor_flying1 data/zurich_city_04_a --json");
  auto opt = std::make_shared<InfoOptions>();
  app.add_option("paths", opt->paths, "Sequence directories or MVSEC *_data.hdf5 files")->required();
  app.add_flag("--json", opt->json, "Print one JSON array (one object per path) instead of text");
  app.add_flag("--drop-unsorted", opt->drop_unsorted,
               "Drop and count events with decreasing timestamps instead of failing");
  app.add_option("--calibration", opt->calibration, "Calibration file (overrides discovery)");
  return [opt] {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& p : opt->paths) {
      nlohmann::json j = describe_sequence(p, *opt);
      if (!opt->json) print_text(j);
      all.push_back(std::move(j));
    }
    if (opt->json) std::cout << all.dump(2) << "\n";
    return kExitOk;
  };
}

}  // namespace esvo::cli
