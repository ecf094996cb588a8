// Reproduces rpg_trajectory_evaluation on ESVO2's published trajectories (tests/data/
// esvo2_trajectories): every statistic of expected_rpg/*.yaml (relative 1e-6, inf == inf,
// nan == nan, zeros exact) and the association pairs of stamped_est_gt_matches.txt.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "esvo/common/error.hpp"
#include "esvo/eval/evaluate.hpp"
#include "esvo/eval/inputs.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::eval {
namespace {
namespace fs = std::filesystem;

double yaml_double(const YAML::Node& n) {
  const std::string s = n.Scalar();
  if (s == ".inf" || s == ".Inf") return std::numeric_limits<double>::infinity();
  if (s == "-.inf" || s == "-.Inf") return -std::numeric_limits<double>::infinity();
  if (s == ".nan" || s == ".NaN" || s == ".NAN") return std::numeric_limits<double>::quiet_NaN();
  return n.as<double>();
}

// rpg's comparison rule: inf == inf, nan == nan, zeros exact, otherwise relative 1e-6.
::testing::AssertionResult same_value(const std::string& what, double expected, double actual) {
  bool ok = false;
  if (std::isnan(expected)) {
    ok = std::isnan(actual);
  } else if (std::isinf(expected)) {
    ok = actual == expected;
  } else if (expected == 0.0) {
    ok = actual == 0.0;
  } else {
    ok = std::isfinite(actual) && std::abs(actual - expected) <= 1e-6 * std::abs(expected);
  }
  if (ok) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << fmt::format("{}: expected {:.17g}, got {:.17g}", what, expected, actual);
}

void expect_stats(const std::string& what, const YAML::Node& expected, const Stats& s) {
  ASSERT_TRUE(expected) << what << " missing in the expected YAML";
  EXPECT_EQ(expected["num_samples"].as<std::size_t>(), s.num_samples) << what;
  EXPECT_TRUE(same_value(what + ".rmse", yaml_double(expected["rmse"]), s.rmse));
  EXPECT_TRUE(same_value(what + ".mean", yaml_double(expected["mean"]), s.mean));
  EXPECT_TRUE(same_value(what + ".median", yaml_double(expected["median"]), s.median));
  EXPECT_TRUE(same_value(what + ".std", yaml_double(expected["std"]), s.std));
  EXPECT_TRUE(same_value(what + ".min", yaml_double(expected["min"]), s.min));
  EXPECT_TRUE(same_value(what + ".max", yaml_double(expected["max"]), s.max));
}

class RpgReproduction : public ::testing::TestWithParam<const char*> {};

TEST_P(RpgReproduction, EveryStatisticAndTheMatchesEqualRpg) {
  const fs::path dir = test::data_path(std::string("esvo2_trajectories/") + GetParam());
  ASSERT_TRUE(fs::is_directory(dir)) << dir;
  const RpgDirInput in = load_rpg_dir(dir);
  const EvaluationResult r = evaluate(in.estimate, in.reference, in.options);
  EXPECT_EQ(r.alignment, Alignment::Se3);  // eval_cfg.yaml says se3

  // Association pairs.
  std::ifstream mf(dir / "expected_rpg/stamped_est_gt_matches.txt");
  ASSERT_TRUE(mf.good());
  std::vector<IndexPair> expected_matches;
  std::size_t a = 0, b = 0;
  while (mf >> a >> b) expected_matches.push_back({a, b});
  ASSERT_EQ(expected_matches.size(), r.matches.size());
  for (std::size_t k = 0; k < expected_matches.size(); ++k) {
    ASSERT_EQ(expected_matches[k], r.matches[k]) << "pair " << k;
  }

  // ATE.
  const YAML::Node ate = YAML::LoadFile((dir / "expected_rpg/absolute_err_statistics_se3_-1.yaml").string());
  expect_stats("ate.trans", ate["trans"], r.ate.trans);
  expect_stats("ate.rot", ate["rot"], r.ate.rot);
  expect_stats("ate.scale", ate["scale"], r.ate.scale);

  // Relative errors: one file per length, named after the length with one decimal.
  ASSERT_EQ(r.relative.size(), 5u);
  std::size_t files = 0;
  for (const auto& entry : fs::directory_iterator(dir / "expected_rpg")) {
    if (entry.path().filename().string().starts_with("relative_error_statistics_")) ++files;
  }
  EXPECT_EQ(files, 5u);
  for (const RelativeError& rel : r.relative) {
    std::string name = fmt::format("{:.1f}", rel.length_m);
    std::replace(name.begin(), name.end(), '.', '_');
    const fs::path f = dir / ("expected_rpg/relative_error_statistics_" + name + ".yaml");
    ASSERT_TRUE(fs::exists(f)) << f;
    const YAML::Node y = YAML::LoadFile(f.string());
    const std::string L = fmt::format("L={}", rel.length_m);
    expect_stats(L + " trans", y["trans"], rel.trans);
    expect_stats(L + " trans_perc", y["trans_perc"], rel.trans_perc);
    expect_stats(L + " rot", y["rot"], rel.rot);
    expect_stats(L + " rot_deg_per_m", y["rot_deg_per_m"], rel.rot_deg_per_m);
    expect_stats(L + " yaw", y["yaw"], rel.yaw);
    expect_stats(L + " gravity", y["gravity"], rel.gravity);
  }
}

INSTANTIATE_TEST_SUITE_P(Esvo2, RpgReproduction,
                         ::testing::Values("mvsec_flying1", "mvsec_flying3", "dsec_04a", "dsec_11a"));

TEST(RpgReproduction, MvsecFlying1AtePrints7_64cm) {
  const RpgDirInput in = load_rpg_dir(test::data_path("esvo2_trajectories/mvsec_flying1"));
  const EvaluationResult r = evaluate(in.estimate, in.reference, in.options);
  EXPECT_EQ(fmt::format("{:.2f} cm", r.ate.trans.rmse * 100.0), "7.64 cm");
  EXPECT_EQ(r.evaluated.size(), 2050u);
  // README: relative error at 2.67 m, trans_perc RMSE 6.08 %.
  EXPECT_DOUBLE_EQ(r.relative.front().length_m, 2.67);
  EXPECT_EQ(fmt::format("{:.2f}", r.relative.front().trans_perc.rmse), "6.08");
}

TEST(RpgDir, AbsentEvalCfgMeansSim3AllFrames) {
  test::TempDir tmp;
  const fs::path src = test::data_path("esvo2_trajectories/mvsec_flying1");
  fs::copy_file(src / "stamped_traj_estimate.txt", tmp / "stamped_traj_estimate.txt");
  fs::copy_file(src / "stamped_groundtruth.txt", tmp / "stamped_groundtruth.txt");
  const RpgDirInput in = load_rpg_dir(tmp.path());
  EXPECT_EQ(in.options.alignment, Alignment::Sim3);
  EXPECT_EQ(in.options.align_frames, -1);
  EXPECT_FALSE(in.options.crop_to_estimate_span);
  EXPECT_FALSE(in.options.interpolate_reference);
}

TEST(RpgDir, StartEndTimeRestrictsTheMatchedPairs) {
  test::TempDir tmp;
  const fs::path src = test::data_path("esvo2_trajectories/mvsec_flying1");
  for (const char* f : {"stamped_traj_estimate.txt", "stamped_groundtruth.txt", "eval_cfg.yaml"}) {
    fs::copy_file(src / f, tmp / f);
  }
  const RpgDirInput full_in = load_rpg_dir(tmp.path());
  const EvaluationResult full = evaluate(full_in.estimate, full_in.reference, full_in.options);
  std::ofstream(tmp / "start_end_time.yaml") << "start_time_sec: 1504645190.0\nend_time_sec: 1504645200.5\n";
  const RpgDirInput in = load_rpg_dir(tmp.path());
  ASSERT_TRUE(in.options.start_ns && in.options.end_ns);
  EXPECT_EQ(*in.options.start_ns, 1504645190'000000000LL);
  const EvaluationResult r = evaluate(in.estimate, in.reference, in.options);
  EXPECT_LT(r.evaluated.size(), full.evaluated.size());
  EXPECT_EQ(r.matches.size(), full.matches.size());  // association is done before the span filter
  for (const IndexPair& m : r.evaluated) {
    EXPECT_GE(in.reference.t_ns[m.reference], *in.options.start_ns);
    EXPECT_LE(in.reference.t_ns[m.reference], *in.options.end_ns);
  }
  EXPECT_LT(r.reference_length_m, full.reference_length_m);
}

TEST(RpgDir, BadAlignTypeNamesTheFile) {
  test::TempDir tmp;
  const fs::path src = test::data_path("esvo2_trajectories/mvsec_flying1");
  fs::copy_file(src / "stamped_traj_estimate.txt", tmp / "stamped_traj_estimate.txt");
  fs::copy_file(src / "stamped_groundtruth.txt", tmp / "stamped_groundtruth.txt");
  std::ofstream(tmp / "eval_cfg.yaml") << "align_type: first_frame\nalign_num_frames: -1\n";
  try {
    (void)load_rpg_dir(tmp.path());
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(e.source().find("eval_cfg.yaml"), std::string::npos);
  }
}

}  // namespace
}  // namespace esvo::eval
