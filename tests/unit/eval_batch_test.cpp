// tools/run_batch with a fake `esvo-cli run` (tests/fixtures/eval/fake_esvo_cli.sh): table outputs,
// parameter grid, failures, resumability after a kill midway, the Slurm array script; and a smoke
// test of eval/plot_trajectory.py.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <thread>

#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::eval {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

const fs::path kSource = ESVO_SOURCE_DIR;
const std::string kRunBatch = (kSource / "tools/run_batch").string();
const std::string kFakeCli = (kSource / "tests/fixtures/eval/fake_esvo_cli.sh").string();

std::string q(const fs::path& p) {
  std::string out = "'";
  out += p.string();
  out += '\'';
  return out;
}

int sh(const std::string& cmd) {
  const int rc = std::system(("bash -c " + std::string("\"") + cmd + " >/dev/null 2>&1\"").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

int count_lines_starting(const fs::path& file, const std::string& prefix) {
  std::ifstream in(file);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) n += line.rfind(prefix + " ", 0) == 0 ? 1 : 0;
  return n;
}

struct Batch {
  test::TempDir tmp{"esvo_batch"};
  fs::path seqs = tmp / "seqs";
  fs::path out = tmp / "out";
  fs::path log = tmp / "invocations.log";
  Batch() {
    for (const char* s : {"mvsec_indoor_flying1", "sim_b", "sim_c"}) fs::create_directories(seqs / s);
  }
  [[nodiscard]] std::string cmd(const std::string& extra = "") const { return cmd_for(q(seqs), extra); }
  [[nodiscard]] std::string cmd_for(const std::string& sequences, const std::string& extra) const {
    return "env FAKE_CLI_LOG=" + q(log) + " " + kRunBatch + " --sequences " + sequences + " --output " + q(out) +
           " --cli " + kFakeCli + " " + extra;
  }
};

TEST(RunBatch, ThreeSequencesInParallelWriteTheTable) {
  Batch b;
  ASSERT_EQ(sh(b.cmd("-j 2")), 0);
  for (const char* s : {"mvsec_indoor_flying1", "sim_b", "sim_c"}) {
    EXPECT_TRUE(fs::exists(b.out / "default" / s / "metrics.json")) << s;
  }
  const std::string md = test::slurp(b.out / "results.md");
  EXPECT_THAT(md, HasSubstr("| default | mvsec_indoor_flying1 | done | 5.50 | 0.450 | 7.64 |"));
  EXPECT_THAT(md, HasSubstr("14.24"));  // the paper's figure beside ours for a matching name
  const std::string csv = test::slurp(b.out / "results.csv");
  EXPECT_THAT(csv, HasSubstr("variant,sequence,status,t_pct"));
  EXPECT_THAT(test::slurp(b.out / "results.json"), HasSubstr("\"realtime_factor\": 1.7"));
  // Rerun: nothing is redone.
  ASSERT_EQ(sh(b.cmd("-j 2")), 0);
  EXPECT_EQ(count_lines_starting(b.log, "sim_b"), 1);
}

// Each job gets `run --threads`: the given count, or the cores shared out between the -j jobs.
TEST(RunBatch, SharesTheCoresBetweenJobsAndThreads) {
  Batch b;
  ASSERT_EQ(sh(b.cmd("-j 1 --threads 3")), 0);
  EXPECT_THAT(test::slurp(b.log), HasSubstr("sim_b  threads=3"));
  Batch c;
  ASSERT_EQ(sh(c.cmd("-j 2")), 0);
  const std::string log = test::slurp(c.log);
  const auto at = log.find("threads=");
  ASSERT_NE(at, std::string::npos) << log;
  const int threads = std::stoi(log.substr(at + 8));
  EXPECT_GE(threads, 1);
  const int cores = std::max(2, static_cast<int>(std::thread::hardware_concurrency()));
  EXPECT_LE(2 * threads, cores) << "-j 2 x --threads " << threads << " on " << cores << " cores";
  EXPECT_NE(sh(c.cmd("--threads 0")), 0);
}

// Datasets on shared storage are linked into a folder: the links are followed, and what is left out
// is named with the reason.
TEST(RunBatch, FollowsSymlinkedSequencesAndNamesWhatItSkips) {
  Batch b;
  const fs::path linked = b.tmp / "linked";
  fs::create_directories(linked);
  for (const char* s : {"mvsec_indoor_flying1", "sim_b", "sim_c"}) fs::create_directory_symlink(b.seqs / s, linked / s);
  fs::create_directory_symlink(b.tmp / "gone", linked / "sim_gone");
  std::ofstream(linked / "notes.txt") << "not a sequence\n";
  const fs::path err = b.tmp / "stderr.txt";
  ASSERT_EQ(std::system(("bash -c \"" + b.cmd_for(q(linked), "-j 2") + " >/dev/null 2>" + q(err) + "\"").c_str()), 0)
      << test::slurp(err);
  for (const char* s : {"mvsec_indoor_flying1", "sim_b", "sim_c"}) {
    EXPECT_TRUE(fs::exists(b.out / "default" / s / "metrics.json")) << s;
  }
  const std::string log = test::slurp(err);
  EXPECT_THAT(log, HasSubstr("skipped " + (linked / "sim_gone").string() + " (broken symbolic link to "));
  EXPECT_THAT(log, HasSubstr("skipped " + (linked / "notes.txt").string() + " (not a directory)"));
  // A list entry that is a link is followed too; a broken one is a usage error naming it.
  std::ofstream(b.tmp / "list.txt") << "linked/sim_b  via_link\nlinked/sim_gone\n";
  EXPECT_EQ(sh(b.cmd_for(q(b.tmp / "list.txt"), "")), 2);
  std::ofstream(b.tmp / "list.txt") << "linked/sim_b  via_link\n";
  ASSERT_EQ(sh(b.cmd_for(q(b.tmp / "list.txt"), "")), 0);
  EXPECT_TRUE(fs::exists(b.out / "default/via_link/metrics.json"));
}

TEST(RunBatch, GridAndFailures) {
  Batch b;
  std::ofstream(b.seqs / "sim_b/fail") << "";
  EXPECT_EQ(sh(b.cmd("-j 2 --grid /frontend/kappa=30,50 --set /seed=3")), 1);
  EXPECT_TRUE(fs::exists(b.out / "frontend.kappa=30/sim_c/metrics.json"));
  EXPECT_TRUE(fs::exists(b.out / "frontend.kappa=50/sim_c/metrics.json"));
  EXPECT_FALSE(fs::exists(b.out / "frontend.kappa=30/sim_b"));
  EXPECT_TRUE(fs::exists(b.out / "frontend.kappa=30/.failed/sim_b/run.log"));
  EXPECT_THAT(test::slurp(b.out / "results.csv"), HasSubstr("frontend.kappa=30,sim_b,failed"));
  EXPECT_THAT(test::slurp(b.log), HasSubstr("sim_c /seed=3 /frontend/kappa=50"));
  // Fix the sequence and rerun: only the failed jobs run again.
  fs::remove(b.seqs / "sim_b/fail");
  EXPECT_EQ(sh(b.cmd("-j 2 --grid /frontend/kappa=30,50 --set /seed=3")), 0);
  EXPECT_EQ(count_lines_starting(b.log, "sim_b"), 4);
  EXPECT_EQ(count_lines_starting(b.log, "sim_c"), 2);
}

TEST(RunBatch, KilledMidwayLeavesNoHalfResultAndResumes) {
  Batch b;
  std::ofstream(b.seqs / "sim_c/sleep") << "30";
  const fs::path pidfile = b.tmp / "pid";
  // Own process group (setsid) so that the kill reaches only this batch and its children.
  ASSERT_EQ(std::system(
                ("bash -c \"setsid " + b.cmd("-j 1") + " >/dev/null 2>&1 & echo \\$! > " + q(pidfile) + "\"").c_str()),
            0);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (count_lines_starting(b.log, "sim_c") == 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  ASSERT_EQ(count_lines_starting(b.log, "sim_c"), 1) << "the batch did not reach the third sequence";
  std::string pid = test::slurp(pidfile);
  while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
  ASSERT_FALSE(pid.empty());
  sh("kill -TERM -- -" + pid);
  for (int i = 0; i < 100 && sh("kill -0 -- -" + pid) == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  EXPECT_TRUE(fs::exists(b.out / "default/mvsec_indoor_flying1/metrics.json"));
  EXPECT_TRUE(fs::exists(b.out / "default/sim_b/metrics.json"));
  EXPECT_FALSE(fs::exists(b.out / "default/sim_c")) << "a killed job must leave no result directory";

  fs::remove(b.seqs / "sim_c/sleep");
  ASSERT_EQ(sh(b.cmd("-j 2")), 0);
  EXPECT_EQ(count_lines_starting(b.log, "mvsec_indoor_flying1"), 1);
  EXPECT_EQ(count_lines_starting(b.log, "sim_b"), 1);
  EXPECT_EQ(count_lines_starting(b.log, "sim_c"), 2);
  EXPECT_TRUE(fs::exists(b.out / "default/sim_c/metrics.json"));
  for (const auto& e : fs::directory_iterator(b.out / "default")) {
    EXPECT_FALSE(e.path().filename().string().starts_with(".tmp.") && fs::exists(e.path() / "metrics.json"))
        << "stale temp dir counted as a result: " << e.path();
  }
  EXPECT_THAT(test::slurp(b.out / "results.md"), HasSubstr("| default | sim_c | done |"));
}

TEST(RunBatch, SlurmArrayTasksRunLocallyWithTheTaskId) {
  Batch b;
  const fs::path script = b.tmp / "array.sh";
  ASSERT_EQ(sh(b.cmd("--slurm " + q(script))), 0);
  const std::string text = test::slurp(script);
  EXPECT_THAT(text, HasSubstr("#SBATCH --array=0-2"));
  EXPECT_FALSE(fs::exists(b.out / "default"));  // nothing ran yet
  for (int id = 0; id < 3; ++id) {
    EXPECT_EQ(sh("FAKE_CLI_LOG=" + q(b.log) + " SLURM_ARRAY_TASK_ID=" + std::to_string(id) + " bash " + q(script)), 0);
  }
  ASSERT_EQ(sh(kRunBatch + " --output " + q(b.out) + " --aggregate-only"), 0);
  const std::string md = test::slurp(b.out / "results.md");
  EXPECT_THAT(md, HasSubstr("| default | sim_b | done |"));
  EXPECT_THAT(md, HasSubstr("| default | sim_c | done |"));
}

TEST(RunBatch, SequenceListFileAndUsageErrors) {
  Batch b;
  std::ofstream(b.tmp / "list.txt") << "# comment\nseqs/sim_b\nseqs/sim_c  renamed_c\n";
  ASSERT_EQ(sh(b.cmd_for(q(b.tmp / "list.txt"), "")), 0);
  EXPECT_TRUE(fs::exists(b.out / "default/renamed_c/metrics.json"));
  EXPECT_TRUE(fs::exists(b.out / "default/sim_b/metrics.json"));
  EXPECT_EQ(sh(kRunBatch + " --output " + q(b.out)), 2);  // no --sequences
  EXPECT_EQ(sh(kRunBatch + " --sequences " + q(b.seqs) + " --output " + q(b.out) + " --cli /nonexistent"), 2);
}

TEST(PlotTrajectory, WritesThreePngsNamedAfterTheSequence) {
  if (!fs::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
  test::TempDir tmp;
  const fs::path d = test::data_path("esvo2_trajectories/mvsec_flying1");
  const std::string cli = ESVO_CLI_PATH;
  ASSERT_EQ(sh(cli + " eval -q --rpg-dir " + q(d) + " --output " + q(tmp / "m.json") + " --aligned-output " +
               q(tmp / "al.tum")),
            0);
  ASSERT_EQ(
      sh("/usr/bin/python3 " + q(kSource / "eval/plot_trajectory.py") + " --estimate " +
         q(d / "stamped_traj_estimate.txt") + " --reference " + q(d / "stamped_groundtruth.txt") + " --aligned " +
         q(tmp / "al.tum") + " --metrics " + q(tmp / "m.json") + " --output " + q(tmp / "png") + " --name flying1"),
      0);
  for (const char* f : {"flying1_xyz.png", "flying1_topview.png", "flying1_relative.png"}) {
    EXPECT_GT(fs::file_size(tmp / "png" / f), 10'000u) << f;
  }
}

}  // namespace
}  // namespace esvo::eval
