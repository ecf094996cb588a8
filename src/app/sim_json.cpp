#include "sim_json.hpp"

#include <nlohmann/json.hpp>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"

namespace esvo::app {
namespace fs = std::filesystem;
using Json = nlohmann::json;

std::vector<TimeWindow> simulated_hover_intervals(const fs::path& dir) {
  const fs::path path = dir / "sim.json";
  std::error_code ec;
  if (dir.empty() || !fs::is_regular_file(path, ec)) return {};
  std::vector<TimeWindow> out;
  try {
    const Json j = Json::parse(io::read_file(path));
    if (!j.contains("hover_intervals_us")) return {};
    for (const Json& w : j.at("hover_intervals_us")) {
      out.push_back({w.at(0).get<std::int64_t>(), w.at(1).get<std::int64_t>()});
    }
  } catch (const Json::exception& e) {
    throw DataError(path.string() + ": hover_intervals_us: expected [[t0_us, t1_us], ...] (" + e.what() + ")");
  }
  return out;
}

}  // namespace esvo::app
