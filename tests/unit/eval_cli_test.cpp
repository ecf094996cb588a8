// esvo-cli eval and check-thresholds: exit codes, outputs, JSON layout; the 4x4 extrinsic parser.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "esvo/common/error.hpp"
#include "esvo/eval/inputs.hpp"
#include "esvo/eval/thresholds.hpp"
#include "esvo/io/trajectory_io.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::eval {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

// ESVO2's published MVSEC indoor_flying1 trajectory with rpg's numbers.
const fs::path& flying1() {
  static const fs::path kDir = test::data_path("esvo2_trajectories/mvsec_flying1");
  return kDir;
}

TEST(EvalCli, RpgDirPrintsTheAteAndWritesTheMetricsJson) {
  test::TempDir tmp;
  const auto r = test::run_cli({"eval", "--rpg-dir", flying1().string(), "--output", (tmp / "m.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("7.64 cm"));
  EXPECT_THAT(r.out, HasSubstr("se3"));
  const auto j = nlohmann::json::parse(test::slurp(tmp / "m.json"));
  const auto& e = j.at("evaluation");
  EXPECT_EQ(e.at("alignment"), "se3");
  EXPECT_EQ(e.at("alignment_source"), "eval_cfg.yaml");
  EXPECT_EQ(e.at("matched_poses"), 2050);
  EXPECT_NEAR(e.at("ate").at("trans_rmse_m").get<double>(), 0.07643793050322735, 1e-12);
  EXPECT_EQ(e.at("relative").at("lengths_m").size(), 5u);
  EXPECT_EQ(e.at("paper").at("lengths_used"), 5);
  for (const char* key : {"rpe_1s", "path_length", "span_s", "ref_extrinsic", "alignment_transform"}) {
    EXPECT_TRUE(e.contains(key)) << key;
  }
  // Key order is fixed (ordered_json): alignment first, path_length last.
  EXPECT_EQ(e.begin().key(), "alignment");
}

TEST(EvalCli, OutputIsDeterministic) {
  test::TempDir tmp;
  for (const char* name : {"a.json", "b.json"}) {
    const auto r = test::run_cli({"eval", "-q", "--rpg-dir", flying1().string(), "--output", (tmp / name).string()});
    ASSERT_EQ(r.exit_code, 0);
  }
  EXPECT_EQ(test::slurp(tmp / "a.json"), test::slurp(tmp / "b.json"));
}

TEST(EvalCli, EstimateReferenceWithAlignedOutputAndExtrinsic) {
  test::TempDir tmp;
  std::ofstream(tmp / "T.txt") << "# T_ref_cam\n1 0 0 0.1\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  const auto r = test::run_cli({"eval", "--estimate", (flying1() / "stamped_traj_estimate.txt").string(), "--reference",
                                (flying1() / "stamped_groundtruth.txt").string(), "--align", "sim3", "--ref-extrinsic",
                                (tmp / "T.txt").string(), "--aligned-output", (tmp / "al.tum").string(), "--output",
                                (tmp / "m.json").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::slurp(tmp / "m.json"));
  EXPECT_EQ(j["evaluation"]["alignment"], "sim3");
  EXPECT_EQ(j["evaluation"]["ref_extrinsic"]["given"], true);
  EXPECT_EQ(j["evaluation"]["ref_extrinsic"]["T_ref_cam"][3], 0.1);
  EXPECT_NE(j["evaluation"]["span_s"]["start"], nullptr);  // cropped to the estimate's span by default
  const io::Trajectory aligned = io::read_tum(tmp / "al.tum");
  const io::Trajectory est = io::read_tum(flying1() / "stamped_traj_estimate.txt");
  EXPECT_EQ(aligned.t_ns, est.t_ns);  // timestamps as written in the estimate
}

TEST(EvalCli, StartEndLengthsAndInterpolation) {
  test::TempDir tmp;
  const std::string est = (flying1() / "stamped_traj_estimate.txt").string();
  const std::string ref = (flying1() / "stamped_groundtruth.txt").string();
  ASSERT_EQ(test::run_cli({"eval", "-q", "-e", est, "-r", ref, "--start", "1504645190", "--end", "1504645200.5",
                           "--lengths", "1,2.5", "--interpolate-reference", "--output", (tmp / "m.json").string()})
                .exit_code,
            0);
  const auto e = nlohmann::json::parse(test::slurp(tmp / "m.json"))["evaluation"];
  EXPECT_EQ(e["span_s"]["start"], 1504645190.0);
  EXPECT_EQ(e["span_s"]["end"], 1504645200.5);
  EXPECT_GE(e["span_s"]["first_matched"].get<double>(), 1504645190.0);
  EXPECT_LE(e["span_s"]["last_matched"].get<double>(), 1504645200.5);
  EXPECT_EQ(e["relative"]["lengths_m"], nlohmann::json::parse("[1.0, 2.5]"));
  EXPECT_EQ(e["reference_interpolated"], true);
  EXPECT_EQ(test::run_cli({"eval", "-e", est, "-r", ref, "--start", "ten"}).exit_code, 2);
}

TEST(EvalCli, ExitCodes) {
  test::TempDir tmp;
  // usage
  EXPECT_EQ(test::run_cli({"eval"}).exit_code, 2);
  EXPECT_EQ(test::run_cli({"eval", "--rpg-dir", flying1().string(), "--align", "sim3"}).exit_code, 2);
  EXPECT_EQ(test::run_cli({"eval", "--rpg-dir", flying1().string(), "--estimate", "x"}).exit_code, 2);
  EXPECT_EQ(test::run_cli({"eval", "-e", "a", "-r", "b", "--align", "bogus"}).exit_code, 2);
  // missing / bad files
  EXPECT_EQ(test::run_cli({"eval", "-e", (tmp / "missing.tum").string(), "-r", "b"}).exit_code, 3);
  std::ofstream(tmp / "bad.tum") << "1.0 2 3\n";
  EXPECT_EQ(test::run_cli({"eval", "-e", (tmp / "bad.tum").string(), "-r", (tmp / "bad.tum").string()}).exit_code, 3);
  // nothing associates
  std::ofstream(tmp / "a.tum") << "1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n";
  std::ofstream(tmp / "b.tum") << "5.0 0 0 0 0 0 0 1\n6.0 1 0 0 0 0 0 1\n";
  const auto r = test::run_cli({"eval", "-e", (tmp / "a.tum").string(), "-r", (tmp / "b.tum").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("associates"));
  EXPECT_FALSE(fs::exists(tmp / "m.json"));
}

TEST(EvalCli, BadExtrinsicIsAnInputError) {
  test::TempDir tmp;
  std::ofstream(tmp / "short.txt") << "1 0 0 0\n0 1 0 0\n";
  const auto r = test::run_cli({"eval", "-e", (flying1() / "stamped_traj_estimate.txt").string(), "-r",
                                (flying1() / "stamped_groundtruth.txt").string(), "--ref-extrinsic",
                                (tmp / "short.txt").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("short.txt"));
}

const char* kThresholds = R"({
  "seq_a": {"/evaluation/paper/t_pct": {"max": 6.0}, "/evaluation/ate/trans_rmse_m": {"min": 0.0, "max": 0.1}},
  "*": {"/evaluation/matched_poses": {"min": 100}}
})";

TEST(Thresholds, PassFailMissingAndWildcard) {
  const auto thr = nlohmann::json::parse(kThresholds);
  auto metrics = nlohmann::json::parse(
      R"({"evaluation": {"paper": {"t_pct": 5.5}, "ate": {"trans_rmse_m": 0.2}, "matched_poses": 500}})");
  auto rows = check_thresholds(thr, "thr.json", "seq_a", metrics);
  ASSERT_EQ(rows.size(), 3u);
  const auto find = [&](const std::string& p) {
    return *std::find_if(rows.begin(), rows.end(), [&](const ThresholdRow& r) { return r.pointer == p; });
  };
  EXPECT_TRUE(find("/evaluation/paper/t_pct").pass);
  EXPECT_FALSE(find("/evaluation/ate/trans_rmse_m").pass);
  EXPECT_TRUE(find("/evaluation/matched_poses").pass);
  const std::string table = format_threshold_table(rows);
  EXPECT_THAT(table, HasSubstr("FAIL"));
  EXPECT_THAT(table, HasSubstr("<= 6"));
  EXPECT_THAT(table, HasSubstr("2 of 3 checks passed"));

  metrics["evaluation"]["paper"]["t_pct"] = nullptr;  // NaN written as null: a failure, not a pass
  rows = check_thresholds(thr, "thr.json", "seq_a", metrics);
  EXPECT_FALSE(find("/evaluation/paper/t_pct").pass);
  EXPECT_FALSE(find("/evaluation/paper/t_pct").value.has_value());

  // A sequence without its own entry gets only the wildcard checks.
  EXPECT_EQ(check_thresholds(thr, "thr.json", "other", metrics).size(), 1u);
  EXPECT_THROW((void)check_thresholds(nlohmann::json::parse(R"({"seq_a": {}})"), "thr.json", "other", metrics),
               ConfigError);
  EXPECT_THROW(
      (void)check_thresholds(nlohmann::json::parse(R"({"s": {"/a": {"below": 1}}})"), "thr.json", "s", metrics),
      ConfigError);
  EXPECT_THROW((void)check_thresholds(nlohmann::json::parse(R"({"s": {"a": {"max": 1}}})"), "thr.json", "s", metrics),
               ConfigError);
}

TEST(Thresholds, CliExitCodesOnFixtureFiles) {
  test::TempDir tmp;
  fs::create_directories(tmp / "seq_a");
  std::ofstream(tmp / "thr.json") << kThresholds;
  std::ofstream(tmp / "seq_a/metrics.json")
      << R"({"evaluation": {"paper": {"t_pct": 5.5}, "ate": {"trans_rmse_m": 0.05}, "matched_poses": 500}})";
  std::ofstream(tmp / "bad.json")
      << R"({"evaluation": {"paper": {"t_pct": 7.5}, "ate": {"trans_rmse_m": 0.05}, "matched_poses": 500}})";
  const auto ok = test::run_cli(
      {"check-thresholds", "-t", (tmp / "thr.json").string(), "-m", (tmp / "seq_a/metrics.json").string()});
  EXPECT_EQ(ok.exit_code, 0) << ok.out << ok.err;
  EXPECT_THAT(ok.out, HasSubstr("seq_a"));
  const auto bad = test::run_cli(
      {"check-thresholds", "-t", (tmp / "thr.json").string(), "-m", "seq_a=" + (tmp / "bad.json").string()});
  EXPECT_EQ(bad.exit_code, 5);
  EXPECT_THAT(bad.out, HasSubstr("FAIL"));
  EXPECT_EQ(test::run_cli(
                {"check-thresholds", "-t", (tmp / "thr.json").string(), "-m", "nosuch=" + (tmp / "bad.json").string()})
                .exit_code,
            0);  // wildcard only: matched_poses passes
  std::ofstream(tmp / "broken.json") << "{";
  EXPECT_EQ(test::run_cli(
                {"check-thresholds", "-t", (tmp / "broken.json").string(), "-m", (tmp / "seq_a/metrics.json").string()})
                .exit_code,
            2);
}

}  // namespace
}  // namespace esvo::eval
