// tools/eval_family on fixture metrics.json files (--no-run): the per-run rows, the mean / median /
// worst against the targets, the share of runs within each per-run target, the reference's motion in
// quiet intervals, a missing run; --help.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <memory>

#include "support/temp_dir.hpp"

namespace esvo::eval {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

const fs::path kSource = ESVO_SOURCE_DIR;

struct Output {
  int exit_code = -1;
  std::string text;
};

Output run_script(const std::string& args) {
  const std::string cmd = (kSource / "tools/eval_family").string() + " " + args + " 2>/dev/null";
  Output out;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.text.append(buf.data(), n);
  const int rc = pclose(pipe);
  out.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  return out;
}

void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string metrics(double t_pct, double r, double ate_m, double ratio, const std::string& hover,
                    const std::string& extra_counts = "") {
  return "{\"counts\": {\"estimates\": 10, \"ok\": 9, \"held\": 1, \"failed\": 0" + extra_counts +
         "}, \"evaluation\": {\"paper\": {\"t_pct\": " + std::to_string(t_pct) +
         ", \"r_deg_per_m\": " + std::to_string(r) + "}, \"ate\": {\"trans_rmse_m\": " + std::to_string(ate_m) +
         "}, \"path_length\": {\"ratio\": " + std::to_string(ratio) + "}" + hover + "}}";
}

struct Fixture {
  test::TempDir tmp{"esvo_family"};
  fs::path families = tmp / "families.json";
  fs::path dir = tmp / "work";
  Fixture() {
    write(families, R"({"families": {"evaluation": [
        {"kind": "mvsec", "preset": "mvsec_varied", "seeds": [1, 2, 3], "duration_s": 20, "format": "mvsec",
         "config": "configs/mvsec_indoor_flying.json"},
        {"kind": "dsec", "preset": "dsec_varied", "seeds": [7, 8], "duration_s": 10, "format": "dsec",
         "config": "configs/dsec_zurich_city.json"}]},
      "targets": {
        "mvsec": {"t_pct_mean_max": 3.0, "t_pct_worst_max": 5.0, "ate_cm_mean_max": 4.0, "ate_cm_worst_max": 8.0,
                  "path_err_pct_max": 3.0, "hover_drift_cm_below": 1.0, "intervals_lost_max": 0},
        "dsec": {"t_pct_mean_max": 1.0, "t_pct_worst_max": 2.0, "r_deg_per_m_max": 0.05, "path_err_pct_max": 2.0,
                 "intervals_lost_max": 0}}})");
    const std::string hover_a = R"(, "hover": {"intervals": [{"drift_m": 0.005}], "max_drift_m": 0.005})";
    const std::string hover_b = R"(, "hover": {"intervals": [{"drift_m": 0.002}], "max_drift_m": 0.002})";
    write(dir / "run/mvsec_varied_1/metrics.json", metrics(2.0, 0.3, 0.03, 1.01, hover_a));
    write(dir / "run/mvsec_varied_2/metrics.json", metrics(4.0, 0.4, 0.05, 0.98, hover_b));
    // mvsec_varied_3 has no run (its simulation failed, say).
    write(dir / "run/dsec_varied_7/metrics.json",
          metrics(0.5, 0.02, 0.1, 1.01, "",
                  R"(, "intervals_recovered": 2, "intervals_bridged": 1, "intervals_interpolated": 4,)"
                  R"( "intervals_extrapolated": 5, "intervals_lost": 0, "intervals_quiet": 3)"));
    // dsec_varied_7's ground truth moves at 1 m/s; two of its records are quiet, 100 ms each.
    write(dir / "sim/dsec_varied_7/groundtruth.tum", "# t x y z qx qy qz qw\n1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n");
    write(dir / "run/dsec_varied_7/estimates.jsonl",
          "{\"t_us\": 1000000, \"recovery\": \"none\"}\n{\"t_us\": 1100000, \"recovery\": \"quiet\"}\n"
          "{\"t_us\": 1200000, \"recovery\": \"interpolated\"}\n{\"t_us\": 1300000, \"recovery\": \"quiet\"}\n");
    write(dir / "run/dsec_varied_8/metrics.json",
          metrics(1.5, 0.06, 0.2, 0.97, "",
                  R"(, "intervals_recovered": 0, "intervals_bridged": 0, "intervals_lost": 1)"));
  }
  [[nodiscard]] std::string args(const std::string& extra = "") const {
    return "--no-run --families '" + families.string() + "' --dir '" + dir.string() + "' " + extra;
  }
};

TEST(EvalFamily, TabulatesEveryRunAndSummarisesAgainstTheTargets) {
  const Fixture f;
  const Output o = run_script(f.args());
  EXPECT_EQ(o.exit_code, 1) << o.text;  // one run is missing
  EXPECT_THAT(
      o.text,
      HasSubstr("| mvsec_varied_1 | 0 | 2.00 | 0.300 | 3.0 | 1.010 | 0.50 | 9/1/0 | - | - | - | - | - | - | - |"));
  EXPECT_THAT(o.text, HasSubstr("| mvsec_varied_3 | 0 | failed |"));
  EXPECT_THAT(o.text,
              HasSubstr("| dsec_varied_8 | 0 | 1.50 | 0.060 | 20.0 | 0.970 | - | 9/1/0 | 0 | 0 | - | - | 1 | - | - |"));
  // MVSEC-like: mean / median of the two runs there are, the missing one fails the worst target.
  EXPECT_THAT(o.text, HasSubstr("MVSEC-like: 3 runs, 2 with metrics.json"));
  EXPECT_THAT(o.text, HasSubstr("| t % | 3.00 | 3.00 | 4.00 (1 missing) | mean <= 3.0, worst <= 5.0 | no |"));
  EXPECT_THAT(o.text, HasSubstr("| ATE cm | 4.0 | 4.0 | 5.0 (1 missing) | mean <= 4.0, worst <= 8.0 | no |"));
  EXPECT_THAT(o.text, HasSubstr("| t % <= 3.0 (the mean target) | 1/3 | 33 % |"));
  EXPECT_THAT(o.text, HasSubstr("| hover drift cm < 1.0 | 2/3 | 67 % |"));
  // A missing intervals_lost count reads as 0 lost intervals.
  EXPECT_THAT(o.text, HasSubstr("| lost intervals <= 0 | 2/3 | 67 % |"));
  // DSEC-like.
  EXPECT_THAT(o.text, HasSubstr("| t % | 1.00 | 1.00 | 1.50 | mean <= 1.0, worst <= 2.0 | yes |"));
  EXPECT_THAT(o.text, HasSubstr("| deg/m | 0.040 | 0.040 | 0.060 | worst <= 0.05 | no |"));
  EXPECT_THAT(o.text, HasSubstr("| path err % | 2.00 | 2.00 | 3.00 | worst <= 2.0 | no |"));
  EXPECT_THAT(o.text, HasSubstr("| lost intervals <= 0 | 1/2 | 50 % |"));
  EXPECT_THAT(o.text, HasSubstr("| all of the above | 1/2 | 50 % |"));
  EXPECT_THAT(
      o.text,
      HasSubstr("| dsec_varied_7 | 0 | 0.50 | 0.020 | 10.0 | 1.010 | - | 9/1/0 | 2 | 1 | 4 | 5 | 0 | 3 | 20.0 |"));
  EXPECT_THAT(
      o.text,
      HasSubstr(
          "intervals over all runs: 2 recovered, 1 bridged, 4 interpolated, 5 extrapolated, 1 lost (1 of 2 runs), "
          "3 quiet (the reference moved 20.0 cm in them, at most 20.0 in a run)"));
  EXPECT_THAT(
      o.text,
      HasSubstr(
          "intervals over all runs: 0 recovered, 0 bridged, 0 interpolated, 0 extrapolated, 0 lost (0 of 3 runs), "
          "0 quiet\n"));
}

TEST(EvalFamily, OnlySelectsOneKind) {
  const Fixture f;
  const Output o = run_script(f.args("--only dsec"));
  EXPECT_EQ(o.exit_code, 0) << o.text;
  EXPECT_THAT(o.text, HasSubstr("DSEC-like: 2 runs"));
  EXPECT_THAT(o.text, Not(HasSubstr("mvsec_varied")));
}

TEST(EvalFamily, HelpAndUsageErrors) {
  const Output help = run_script("--help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_THAT(help.text, HasSubstr("--family"));
  EXPECT_THAT(help.text, HasSubstr("never tuned on"));
  EXPECT_EQ(run_script("--family nope").exit_code, 2);
  EXPECT_EQ(run_script("--ransac-seeds 1,x").exit_code, 2);
  EXPECT_EQ(run_script("--cli /nonexistent/esvo-cli --dir /tmp").exit_code, 2);
}

TEST(EvalFamily, TheShippedFamilyFileHasTheFrozenSplit) {
  // 20 MVSEC-like and 10 DSEC-like evaluation sequences; tuning and evaluation seeds never overlap.
  const Fixture f;
  const Output o = run_script("--no-run --dir '" + f.dir.string() + "'");
  EXPECT_THAT(o.text, HasSubstr("MVSEC-like: 20 runs"));
  EXPECT_THAT(o.text, HasSubstr("DSEC-like: 10 runs"));
  EXPECT_THAT(o.text, HasSubstr("| mvsec_varied_4001 | 0 | failed |"));
  const Output t = run_script("--no-run --family tuning --dir '" + f.dir.string() + "'");
  EXPECT_THAT(t.text, HasSubstr("MVSEC-like: 10 runs"));
  EXPECT_THAT(t.text, HasSubstr("DSEC-like: 5 runs"));
  EXPECT_THAT(t.text, Not(HasSubstr("_40")));
  EXPECT_THAT(t.text, Not(HasSubstr("_41")));
}

}  // namespace
}  // namespace esvo::eval
