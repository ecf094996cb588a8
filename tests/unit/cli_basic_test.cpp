// CLI: exit codes, help text of every subcommand, validate reporting all problems, run refusing a
// non-empty output directory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "cli/commands.hpp"
#include "esvo/io/atomic_file.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"

namespace esvo {
namespace {
using ::testing::HasSubstr;
namespace fs = std::filesystem;

TEST(Cli, EverySubcommandHasHelpWithExampleAndExitCodes) {
  for (const auto& cmd : cli::command_table()) {
    SCOPED_TRACE(cmd.name);
    const auto r = test::run_cli({cmd.name, "--help"});
    EXPECT_EQ(r.exit_code, 0);
    EXPECT_THAT(r.out, HasSubstr("Example:"));
    EXPECT_THAT(r.out, HasSubstr("Exit codes:"));
  }
}

TEST(Cli, NoSubcommandIsAUsageError) { EXPECT_EQ(test::run_cli({}).exit_code, cli::kExitUsage); }
TEST(Cli, UnknownOptionIsAUsageError) { EXPECT_EQ(test::run_cli({"version", "--bogus"}).exit_code, cli::kExitUsage); }

TEST(Cli, VersionPrintsVersion) {
  const auto r = test::run_cli({"version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_THAT(r.out, HasSubstr("esvo-cli 0."));
}

TEST(Cli, ValidateReportsAllThreeMistakesWithPointers) {
  test::TempDir dir;
  io::write_file_atomic(dir / "bad.json", R"({
    "schema_version": 1,
    "frontend": {"arc_star": {"filter_ms": 50}},
    "estimation": {"ransac": {"iterations": "fifty", "inlier_threshold_px": -2}}
  })");
  const auto r = test::run_cli({"validate", "--config", (dir / "bad.json").string()});
  EXPECT_EQ(r.exit_code, cli::kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("3 problems"));
  EXPECT_THAT(r.err, HasSubstr("/frontend/arc_star/filter_ms: unknown key (did you mean \"filter_us\"?)"));
  EXPECT_THAT(r.err, HasSubstr("/estimation/ransac/iterations = \"fifty\": expected an integer"));
  EXPECT_THAT(r.err, HasSubstr("/estimation/ransac/inlier_threshold_px = -2: violated constraint"));
}

TEST(Cli, ValidatePrintsResolvedConfig) {
  const auto r =
      test::run_cli({"validate", "--config", std::string(ESVO_SOURCE_DIR) + "/configs/mvsec_indoor_flying.json"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("\"events_per_estimate\": 20000"));
}

TEST(Cli, MissingConfigFileIsAUsageError) {
  EXPECT_EQ(test::run_cli({"validate", "--config", "/nonexistent.json"}).exit_code, cli::kExitUsage);
}

TEST(Cli, RunRefusesNonEmptyOutputDirAndChangesNothing) {
  test::TempDir dir;
  const fs::path out = dir / "out";
  fs::create_directories(out);
  io::write_file_atomic(out / "keep.txt", "precious");
  const auto r = test::run_cli({"run", "--config", std::string(ESVO_SOURCE_DIR) + "/configs/mvsec_indoor_flying.json",
                                "--output", out.string(), "--input", "/nonexistent"});
  EXPECT_EQ(r.exit_code, cli::kExitUsage);
  EXPECT_THAT(r.err, HasSubstr("not empty"));
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(out)) ++n;
  EXPECT_EQ(n, 1U);
  EXPECT_EQ(test::slurp(out / "keep.txt"), "precious");
}

TEST(Cli, BinaryRunsAndMapsExitCodes) {
  const auto ok = test::run_cli_binary({"version"});
  EXPECT_EQ(ok.exit_code, 0);
  const auto bad = test::run_cli_binary({"validate", "--config", std::string(ESVO_SOURCE_DIR) + "/README.md"});
  EXPECT_EQ(bad.exit_code, cli::kExitUsage);
  EXPECT_THAT(bad.err, HasSubstr("not valid JSON"));
}

}  // namespace
}  // namespace esvo
