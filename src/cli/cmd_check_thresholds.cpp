// esvo-cli check-thresholds: the CI harness comparing metrics.json values with checked-in limits.
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "esvo/common/error.hpp"
#include "esvo/eval/thresholds.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::cli {
namespace {

constexpr int kExitThresholdFailed = 5;

nlohmann::json load_json(const std::filesystem::path& path, bool config) {
  const std::string text = io::read_file(path);
  try {
    return nlohmann::json::parse(text, nullptr, true, /*ignore_comments=*/true);
  } catch (const nlohmann::json::parse_error& e) {
    if (config) throw ConfigError(path.string(), {{"", fmt::format("not valid JSON: {}", e.what())}});
    throw DataError(fmt::format("{}: not valid JSON: {}", path.string(), e.what()));
  }
}

}  // namespace

Action setup_check_thresholds(CLI::App& app, const GlobalOptions& /*global*/) {
  describe(app,
           "Compare metrics.json values (JSON pointers) with the limits of a thresholds file "
           "{\"<sequence>\": {\"/evaluation/paper/t_pct\": {\"max\": 6.0}, ...}, \"*\": {...}} and print a table "
           "metric / value / threshold / pass. Exit 0 when every check passes, 5 when one fails "
           "(or a value is missing).",
           "esvo-cli check-thresholds --thresholds tests/thresholds.json --metrics out/sim_hover/metrics.json");
  struct Options {
    std::string thresholds;
    std::vector<std::string> metrics;
  };
  auto opt = std::make_shared<Options>();
  app.add_option("--thresholds,-t", opt->thresholds, "Thresholds JSON file")->required();
  app.add_option("--metrics,-m", opt->metrics,
                 "[SEQUENCE=]metrics.json (repeatable); the sequence defaults to the name of the file's folder")
      ->required();
  return [opt] {
    const nlohmann::json thresholds = load_json(opt->thresholds, /*config=*/true);
    std::vector<eval::ThresholdRow> rows;
    for (const std::string& spec : opt->metrics) {
      std::string sequence;
      std::filesystem::path path = spec;
      if (const auto eq = spec.find('='); eq != std::string::npos) {
        sequence = spec.substr(0, eq);
        path = spec.substr(eq + 1);
      } else {
        sequence = std::filesystem::absolute(path).parent_path().filename().string();
      }
      const nlohmann::json metrics = load_json(path, /*config=*/false);
      auto r = eval::check_thresholds(thresholds, opt->thresholds, sequence, metrics);
      rows.insert(rows.end(), r.begin(), r.end());
    }
    std::cout << eval::format_threshold_table(rows);
    const bool ok = std::all_of(rows.begin(), rows.end(), [](const eval::ThresholdRow& r) { return r.pass; });
    return ok ? kExitOk : kExitThresholdFailed;
  };
}

}  // namespace esvo::cli
