#include "esvo/config/run_config_json.hpp"

#include <fmt/format.h>

#include "esvo/io/atomic_file.hpp"

namespace esvo::config {

std::vector<ConfigIssue> validate(const RunConfig& c) {
  std::vector<ConfigIssue> issues;
  const auto add = [&issues](std::string_view at, std::vector<ConfigIssue> found) {
    for (ConfigIssue& i : prefixed(at, std::move(found))) issues.push_back(std::move(i));
  };
  add("/input", c.input.check());
  add("/frontend", c.frontend.check());
  add("/estimation", c.estimation.check());
  add("/pipeline", c.pipeline.check());
  add("/evaluation", c.evaluation.check());
  return issues;
}

RunConfig parse_run_config(const Json& j, const std::string& source) {
  std::vector<ConfigIssue> issues;
  if (!j.is_object()) {
    issues.push_back({"", "expected a JSON object at the top level"});
    throw ConfigError(source, issues);
  }
  if (!j.contains("schema_version")) {
    issues.push_back({"/schema_version", fmt::format("required key is missing (current version: {})", kSchemaVersion)});
  }
  RunConfig c;
  JsonParseVisitor v(j, "", &issues);
  visit_fields(v, c);
  v.finish();
  if (issues.empty()) issues = validate(c);
  if (!issues.empty()) throw ConfigError(source, issues);
  return c;
}

void apply_overrides(Json* document, const std::vector<std::string>& overrides) {
  std::vector<ConfigIssue> issues;
  for (const auto& o : overrides) {
    const auto eq = o.find('=');
    if (o.empty() || o[0] != '/' || eq == std::string::npos) {
      issues.push_back({o, "expected --set /json/pointer=value"});
      continue;
    }
    const std::string pointer = o.substr(0, eq);
    const std::string text = o.substr(eq + 1);
    Json value = Json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (value.is_discarded()) value = text;  // not JSON: a plain string
    try {
      (*document)[Json::json_pointer(pointer)] = value;
    } catch (const Json::exception& e) {
      issues.push_back({pointer, fmt::format("cannot set this pointer ({})", e.what())});
    }
  }
  if (!issues.empty()) throw ConfigError("--set", issues);
}

RunConfig load_run_config(const std::filesystem::path& path, const std::vector<std::string>& overrides) {
  const std::string text = io::read_file(path);
  Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false, /*ignore_comments=*/true);
  if (j.is_discarded()) {
    // Re-parse with exceptions for the position of the syntax error.
    std::string detail;
    try {
      const Json ignored = Json::parse(text, nullptr, true, true);
      (void)ignored;
    } catch (const Json::parse_error& e) {
      detail = e.what();
    }
    throw ConfigError(path.string(), {{"", "not valid JSON: " + detail}});
  }
  apply_overrides(&j, overrides);
  return parse_run_config(j, path.string());
}

OrderedJson to_json(const RunConfig& config) { return struct_to_json(config); }

std::string to_json_string(const RunConfig& config) { return to_json(config).dump(2) + "\n"; }

}  // namespace esvo::config
