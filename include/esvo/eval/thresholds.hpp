#pragma once
// CI threshold harness: compares values of a metrics.json, addressed by JSON pointers, against a
// checked-in thresholds file
//
//   { "<sequence>": { "/evaluation/paper/t_pct": {"max": 6.0},
//                     "/evaluation/ate/trans_rmse_m": {"min": 0.0, "max": 0.5} },
//     "*": { ... applies to every sequence, a sequence's own entry overrides the same pointer } }
//
// A check passes when the value exists, is a finite number, and min <= value <= max (each bound
// optional, at least one given).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace esvo::eval {

struct ThresholdRow {
  std::string sequence;
  std::string pointer;
  std::optional<double> value;  // nullopt: missing, null or not a number
  std::optional<double> min, max;
  bool pass = false;
};

// Throws ConfigError (naming `thresholds_source` and the pointer) for a malformed thresholds file,
// or when `sequence` has no entry and there is no "*" entry.
[[nodiscard]] std::vector<ThresholdRow> check_thresholds(const nlohmann::json& thresholds,
                                                         const std::string& thresholds_source,
                                                         const std::string& sequence, const nlohmann::json& metrics);

// "sequence  metric  value  threshold  pass" table, one line per row, and a summary line.
[[nodiscard]] std::string format_threshold_table(const std::vector<ThresholdRow>& rows);

}  // namespace esvo::eval
