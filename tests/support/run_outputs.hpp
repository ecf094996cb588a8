#pragma once
// Reading a run's output files in tests.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <vector>

namespace esvo::test {

// The lines of `run_dir`/estimates.jsonl, parsed (empty if the file is missing).
[[nodiscard]] std::vector<nlohmann::json> estimate_lines(const std::filesystem::path& run_dir);

}  // namespace esvo::test
