// CI metric thresholds: the clipped simulator sequences of tests/thresholds/ci_sequences.json run
// through `esvo-cli run` (which evaluates against the simulator's ground truth), then
// `esvo-cli check-thresholds` compares their metrics.json with tests/thresholds/ci_thresholds.json
// and prints the metric / value / threshold table. The thresholds are the measured values with a
// 30 % margin (README "CI thresholds"), so a 30 % regression fails.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/cli_runner.hpp"
#include "support/sim_sequences.hpp"
#include "support/temp_dir.hpp"

namespace esvo {
namespace {
namespace fs = std::filesystem;
using Json = nlohmann::json;

const fs::path kRoot(ESVO_SOURCE_DIR);

class CiThresholds : public ::testing::TestWithParam<std::string> {};

Json sequence_spec(const std::string& name) {
  const Json all = Json::parse(test::slurp(kRoot / "tests/thresholds/ci_sequences.json"));
  for (const auto& s : all["sequences"]) {
    if (s["name"] == name) return s;
  }
  ADD_FAILURE() << "no sequence " << name;
  return {};
}

TEST_P(CiThresholds, MetricsWithinThresholds) {
  const Json spec = sequence_spec(GetParam());
  ASSERT_FALSE(spec.is_null());
  const fs::path seq = test::ensure_sim_sequence(spec["preset"], spec["duration_s"], spec["seed"], spec["format"]);
  test::TempDir tmp;
  const fs::path out = tmp / GetParam();
  const auto run = test::run_cli({"run", "--config", (kRoot / spec["config"].get<std::string>()).string(), "--input",
                                  seq.string(), "--output", out.string(), "--quiet"});
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto check =
      test::run_cli({"check-thresholds", "--thresholds", (kRoot / "tests/thresholds/ci_thresholds.json").string(),
                     "--metrics", GetParam() + "=" + (out / "metrics.json").string()});
  std::cout << check.out;
  EXPECT_EQ(check.exit_code, 0) << check.out << check.err;
}

INSTANTIATE_TEST_SUITE_P(Sim, CiThresholds, ::testing::Values("ci_mvsec", "ci_dsec"));

}  // namespace
}  // namespace esvo
