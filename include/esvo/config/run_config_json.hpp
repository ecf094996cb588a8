#pragma once
// Loading, validating and saving the run configuration.

#include <filesystem>
#include <string>
#include <vector>

#include "esvo/config/run_config.hpp"
#include "esvo/io/json_visitors.hpp"

namespace esvo::config {

// Parses a config document (comments allowed). `schema_version` is required; every problem is
// collected and thrown as one ConfigError naming `source`. Cross-field checks are included.
[[nodiscard]] RunConfig parse_run_config(const Json& j, const std::string& source);

// Reads `path` (IoError if unreadable, ConfigError if not JSON), applies `overrides`
// ("/json/pointer=value", value parsed as JSON or else taken as a string) and parses.
[[nodiscard]] RunConfig load_run_config(const std::filesystem::path& path,
                                        const std::vector<std::string>& overrides = {});

// Applies "/json/pointer=value" overrides to a document; throws ConfigError for malformed ones.
void apply_overrides(Json* document, const std::vector<std::string>& overrides);

// Every field, defaults filled in, keys in declaration order; dump(2) + "\n" for files.
[[nodiscard]] OrderedJson to_json(const RunConfig& config);
[[nodiscard]] std::string to_json_string(const RunConfig& config);

// Cross-field validation: every module config's check(), with full pointers; empty when valid.
[[nodiscard]] std::vector<ConfigIssue> validate(const RunConfig& config);

}  // namespace esvo::config
