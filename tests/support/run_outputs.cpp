#include "support/run_outputs.hpp"

#include <sstream>
#include <string>

#include "support/temp_dir.hpp"

namespace esvo::test {

std::vector<nlohmann::json> estimate_lines(const std::filesystem::path& run_dir) {
  std::vector<nlohmann::json> lines;
  std::istringstream in(slurp(run_dir / "estimates.jsonl"));
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

}  // namespace esvo::test
