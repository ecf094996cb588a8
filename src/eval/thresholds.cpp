#include "esvo/eval/thresholds.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "esvo/common/error.hpp"

namespace esvo::eval {
namespace {

using Json = nlohmann::json;

struct Bounds {
  std::optional<double> min, max;
};

std::map<std::string, Bounds> parse_entry(const Json& entry, const std::string& source, const std::string& seq) {
  std::map<std::string, Bounds> out;
  std::vector<ConfigIssue> issues;
  if (!entry.is_object()) throw ConfigError(source, {{"/" + seq, "expected an object of JSON pointer -> {min, max}"}});
  for (const auto& [pointer, spec] : entry.items()) {
    const std::string where = "/" + seq + "/" + pointer;
    if (pointer.empty() || pointer[0] != '/') {
      issues.push_back({where, "key must be a JSON pointer starting with '/'"});
      continue;
    }
    try {
      (void)Json::json_pointer(pointer);
    } catch (const Json::exception& e) {
      issues.push_back({where, fmt::format("invalid JSON pointer: {}", e.what())});
      continue;
    }
    if (!spec.is_object()) {
      issues.push_back({where, "expected {\"min\": number} and/or {\"max\": number}"});
      continue;
    }
    Bounds b;
    for (const auto& [k, v] : spec.items()) {
      if ((k != "min" && k != "max") || !v.is_number()) {
        issues.push_back({where + "/" + k, "only numeric \"min\" and \"max\" are allowed"});
        continue;
      }
      (k == "min" ? b.min : b.max) = v.get<double>();
    }
    if (!b.min && !b.max) issues.push_back({where, "needs \"min\" or \"max\""});
    out[pointer] = b;
  }
  if (!issues.empty()) throw ConfigError(source, issues);
  return out;
}

std::string num(double x) { return fmt::format("{:.6g}", x); }

}  // namespace

std::vector<ThresholdRow> check_thresholds(const Json& thresholds, const std::string& source,
                                           const std::string& sequence, const Json& metrics) {
  if (!thresholds.is_object()) throw ConfigError(source, {{"", "expected an object: sequence -> checks"}});
  std::map<std::string, Bounds> checks;
  if (thresholds.contains("*")) checks = parse_entry(thresholds["*"], source, "*");
  if (thresholds.contains(sequence)) {
    for (auto& [p, b] : parse_entry(thresholds[sequence], source, sequence)) checks[p] = b;
  } else if (!thresholds.contains("*")) {
    throw ConfigError(source, {{"/" + sequence, "no thresholds for this sequence (and no \"*\" entry)"}});
  }
  std::vector<ThresholdRow> rows;
  for (const auto& [pointer, b] : checks) {
    ThresholdRow row;
    row.sequence = sequence;
    row.pointer = pointer;
    row.min = b.min;
    row.max = b.max;
    const Json::json_pointer ptr(pointer);
    if (metrics.contains(ptr) && metrics.at(ptr).is_number()) {
      const double v = metrics.at(ptr).get<double>();
      if (std::isfinite(v)) row.value = v;
    }
    row.pass = row.value && (!b.min || *row.value >= *b.min) && (!b.max || *row.value <= *b.max);
    rows.push_back(row);
  }
  return rows;
}

std::string format_threshold_table(const std::vector<ThresholdRow>& rows) {
  std::size_t w_seq = 8, w_ptr = 6;
  for (const auto& r : rows) {
    w_seq = std::max(w_seq, r.sequence.size());
    w_ptr = std::max(w_ptr, r.pointer.size());
  }
  std::string out = fmt::format("{:<{}}  {:<{}}  {:>{}}  {:<{}}  {}\n", "sequence", w_seq, "metric", w_ptr, "value", 14,
                                "threshold", 26, "pass");
  std::size_t failed = 0;
  for (const auto& r : rows) {
    std::string thr;
    if (r.min && r.max) {
      thr = fmt::format("{} <= x <= {}", num(*r.min), num(*r.max));
    } else if (r.max) {
      thr = fmt::format("<= {}", num(*r.max));
    } else if (r.min) {
      thr = fmt::format(">= {}", num(*r.min));
    }
    if (!r.pass) ++failed;
    out += fmt::format("{:<{}}  {:<{}}  {:>{}}  {:<{}}  {}\n", r.sequence, w_seq, r.pointer, w_ptr,
                       r.value ? num(*r.value) : std::string("missing"), 14, thr, 26, r.pass ? "PASS" : "FAIL");
  }
  out += fmt::format("{} of {} checks passed{}\n", rows.size() - failed, rows.size(), failed ? " — FAILED" : "");
  return out;
}

}  // namespace esvo::eval
