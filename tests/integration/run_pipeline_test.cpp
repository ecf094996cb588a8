// End to end through the CLI on simulated sequences in the exact MVSEC and DSEC layouts: the output
// files, determinism (two runs, reader chunk sizes, re-run from config.resolved.json), the seed
// reaching RANSAC, exit codes 3 and 4.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "esvo/geometry/se3.hpp"
#include "esvo/io/trajectory_io.hpp"
#include "support/cli_runner.hpp"
#include "support/run_outputs.hpp"
#include "support/sim_sequences.hpp"
#include "support/temp_dir.hpp"

namespace esvo {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Json = nlohmann::json;

const std::string kMvsecConfig = std::string(ESVO_SOURCE_DIR) + "/configs/mvsec_indoor_flying.json";
const std::string kDsecConfig = std::string(ESVO_SOURCE_DIR) + "/configs/dsec_zurich_city.json";

fs::path mvsec_sequence() { return test::ensure_sim_sequence("tiny_mvsec", 2.0, 7, "mvsec"); }

test::CliResult run(const fs::path& input, const fs::path& out, const std::vector<std::string>& extra = {},
                    const std::string& config = kMvsecConfig) {
  std::vector<std::string> args{"run",          "--config", config,       "--input",
                                input.string(), "--output", out.string(), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return test::run_cli(args);
}

// metrics.json without its wall-clock sections and the config hash (README "Output formats": determinism).
Json deterministic_metrics(const fs::path& dir) {
  Json m = Json::parse(test::slurp(dir / "metrics.json"));
  for (const char* k : {"throughput", "timing", "provenance", "config_hash"}) m.erase(k);
  return m;
}

void expect_same_outputs(const fs::path& a, const fs::path& b) {
  EXPECT_EQ(test::slurp(a / "trajectory.tum"), test::slurp(b / "trajectory.tum"));
  EXPECT_EQ(test::slurp(a / "estimates.jsonl"), test::slurp(b / "estimates.jsonl"));
  EXPECT_EQ(deterministic_metrics(a), deterministic_metrics(b));
}

// For the failure tests: most first attempts fail (RANSAC needs 300 inliers, so only frames with more
// succeed), the reference is never renewed for lack of inliers, and failures keep their interval
// (failure_interval_scale 1: the gaps, not the trigger, are tested); then `extra`.
std::vector<std::string> failing_args(std::initializer_list<std::string> extra = {}) {
  std::vector<std::string> args{"--set", "/estimation/ransac/min_inliers=300",
                                "--set", "/pipeline/keyframe/min_inliers=0",
                                "--set", "/pipeline/trigger/failure_interval_scale=1"};
  args.insert(args.end(), extra);
  return args;
}

// The world is anchored at the first frame with enough stereo matches; earlier frames are counted,
// not written as estimates.
TEST(RunPipeline, WorldAnchorWaitsForEnoughStereoMatches) {
  test::TempDir tmp;
  const auto first = [](const fs::path& dir) { return test::estimate_lines(dir).at(0); };
  ASSERT_EQ(run(mvsec_sequence(), tmp / "a0", {"--set", "/pipeline/anchor_min_stereo=0"}).exit_code, 0);
  const Json m0 = Json::parse(test::slurp(tmp / "a0/metrics.json"));
  EXPECT_EQ(m0["counts"]["frames_before_anchor"].get<int>(), 0);
  const int early = first(tmp / "a0")["stereo_matches"].get<int>();
  const int need = early + 50;
  ASSERT_EQ(
      run(mvsec_sequence(), tmp / "a1", {"--set", "/pipeline/anchor_min_stereo=" + std::to_string(need)}).exit_code, 0);
  const Json m1 = Json::parse(test::slurp(tmp / "a1/metrics.json"));
  const Json e1 = first(tmp / "a1");
  EXPECT_EQ(e1["status"], "held");
  EXPECT_GE(e1["stereo_matches"].get<int>(), need);
  EXPECT_GT(e1["t_us"].get<std::int64_t>(), first(tmp / "a0")["t_us"].get<std::int64_t>());
  const int skipped = m1["counts"]["frames_before_anchor"].get<int>();
  EXPECT_GT(skipped, 0);
  EXPECT_EQ(m1["counts"]["estimates"].get<int>() + skipped, m0["counts"]["estimates"].get<int>());
}

TEST(RunPipeline, MvsecWritesExactlyTheDocumentedFiles) {
  test::TempDir tmp;
  const auto r = run(mvsec_sequence(), tmp / "out");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(tmp / "out")) files.insert(e.path().filename().string());
  EXPECT_EQ(files,
            (std::set<std::string>{"trajectory.tum", "estimates.jsonl", "metrics.json", "config.resolved.json"}));
  const std::string traj = test::slurp(tmp / "out/trajectory.tum");
  EXPECT_THAT(traj, HasSubstr("# pose: T_world_cam of the raw (unrectified) left event camera"));
  const Json m = Json::parse(test::slurp(tmp / "out/metrics.json"));
  EXPECT_EQ(m["input"]["kind"], "mvsec");
  EXPECT_GT(m["counts"]["ok"].get<int>(), 0);
  EXPECT_EQ(m["counts"]["estimates"].get<int>(),
            m["counts"]["ok"].get<int>() + m["counts"]["held"].get<int>() + m["counts"]["failed"].get<int>());
  // The simulator's groundtruth.tum is discovered and evaluated against, se3-aligned.
  ASSERT_TRUE(m["evaluation"].contains("paper")) << m["evaluation"].dump();
  EXPECT_EQ(m["evaluation"]["alignment"], "se3");
  EXPECT_GT(m["evaluation"]["matched_poses"].get<int>(), 10);
  // Its sim.json has one hover interval: the drift over it is reported.
  ASSERT_TRUE(m["evaluation"].contains("hover")) << m["evaluation"].dump();
  ASSERT_EQ(m["evaluation"]["hover"]["intervals"].size(), 1U);
  EXPECT_GT(m["evaluation"]["hover"]["intervals"][0]["poses"].get<int>(), 1);
  EXPECT_GE(m["evaluation"]["hover"]["max_drift_m"].get<double>(), 0.0);
  for (const char* k : {"throughput", "timing", "provenance"}) EXPECT_TRUE(m.contains(k)) << k;
  // One estimates.jsonl line per estimate, each a JSON object with the documented keys.
  int n = 0;
  for (const Json& e : test::estimate_lines(tmp / "out")) {
    for (const char* k :
         {"t_us", "status", "reference", "corners_left", "corners_right", "stereo_matches", "temporal_matches",
          "circular_matches", "ransac_hypotheses", "inliers", "samples", "rmse_px", "gn_iterations"}) {
      ASSERT_TRUE(e.contains(k)) << k;
    }
    ++n;
  }
  EXPECT_EQ(n, m["counts"]["estimates"].get<int>());
}

TEST(RunPipeline, TwoRunsAreByteIdentical) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "a").exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "b").exit_code, 0);
  expect_same_outputs(tmp / "a", tmp / "b");
}

TEST(RunPipeline, ReaderChunkSizeDoesNotChangeResults) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "c1", {"--set", "/input/read_chunk_us=1000"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "c50", {"--set", "/input/read_chunk_us=50000"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "c7", {"--set", "/input/read_chunk_us=7000"}).exit_code, 0);
  expect_same_outputs(tmp / "c1", tmp / "c50");
  expect_same_outputs(tmp / "c7", tmp / "c50");
}

// /pipeline/threads: the cameras' event maps, the per-feature searches and the reader's prefetch run
// concurrently, and the outputs are those of the single-threaded run byte for byte (the config hash
// too: the thread count is not part of it). Also with another chunk size (whose config hash differs),
// on both layouts, and, on a clipped window, on the non-deferred paths (corner stereo, corner temporal
// matching, the local disparity window).
TEST(RunPipeline, ThreadCountDoesNotChangeResults) {
  test::TempDir tmp;
  const auto same_bytes = [](const fs::path& a, const fs::path& b, bool same_config = true) {
    EXPECT_EQ(test::slurp(a / "trajectory.tum"), test::slurp(b / "trajectory.tum")) << b;
    EXPECT_EQ(test::slurp(a / "estimates.jsonl"), test::slurp(b / "estimates.jsonl")) << b;
    Json ma = Json::parse(test::slurp(a / "metrics.json"));
    Json mb = Json::parse(test::slurp(b / "metrics.json"));
    EXPECT_EQ(mb["timing"]["threads"], 4);
    for (const char* k : {"throughput", "timing", "provenance"}) {
      ma.erase(k);
      mb.erase(k);
    }
    if (!same_config) {
      ma.erase("config_hash");
      mb.erase("config_hash");
    }
    EXPECT_EQ(ma, mb) << b;
  };
  ASSERT_EQ(run(mvsec_sequence(), tmp / "m1", {"--threads", "1"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "m4", {"--threads", "4"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "m4c", {"--threads", "4", "--set", "/input/read_chunk_us=7000"}).exit_code, 0);
  same_bytes(tmp / "m1", tmp / "m4");
  same_bytes(tmp / "m1", tmp / "m4c", /*same_config=*/false);
  EXPECT_GT(Json::parse(test::slurp(tmp / "m1/metrics.json"))["counts"]["ok"].get<int>(), 0);

  const fs::path dsec = test::ensure_sim_sequence("tiny_dsec", 1.0, 7, "dsec");
  ASSERT_EQ(run(dsec, tmp / "d1", {"--threads", "1"}, kDsecConfig).exit_code, 0);
  ASSERT_EQ(run(dsec, tmp / "d4", {"--threads", "4"}, kDsecConfig).exit_code, 0);
  same_bytes(tmp / "d1", tmp / "d4");

  const std::vector<std::string> variants[] = {
      {"--set", "/frontend/temporal/mode=corners"},
      {"--set", "/frontend/stereo/mode=corners", "--set", "/frontend/temporal/mode=corners"},
      {"--set", "/frontend/circular/local_disparity_px=2"}};
  int n = 0;
  for (const std::vector<std::string>& v : variants) {
    std::string name = "v";
    name += std::to_string(n++);
    std::vector<std::string> one = v;
    one.insert(one.end(), {"--set", "/input/window/duration_s=1"});
    std::vector<std::string> four = one;
    one.insert(one.end(), {"--threads", "1"});
    four.insert(four.end(), {"--threads", "4"});
    ASSERT_EQ(run(mvsec_sequence(), tmp / (name + "_1"), one).exit_code, 0) << name;
    ASSERT_EQ(run(mvsec_sequence(), tmp / (name + "_4"), four).exit_code, 0) << name;
    same_bytes(tmp / (name + "_1"), tmp / (name + "_4"));
  }
}

TEST(RunPipeline, RerunFromResolvedConfigReproduces) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "a", {"--seed", "3"}).exit_code, 0);
  const auto r = test::run_cli(
      {"run", "--config", (tmp / "a/config.resolved.json").string(), "--output", (tmp / "b").string(), "--quiet"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  expect_same_outputs(tmp / "a", tmp / "b");
  EXPECT_EQ(test::slurp(tmp / "a/config.resolved.json"), test::slurp(tmp / "b/config.resolved.json"));
}

TEST(RunPipeline, SeedChangesRansacSamples) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "s0", {"--seed", "0"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "s1", {"--seed", "1"}).exit_code, 0);
  EXPECT_NE(test::slurp(tmp / "s0/estimates.jsonl"), test::slurp(tmp / "s1/estimates.jsonl"));
  EXPECT_EQ(Json::parse(test::slurp(tmp / "s1/metrics.json"))["seed"], 1);
}

// keyframe.corner_ahead_ratio skips the left Arc* through intervals whose frame is predicted only to
// track. Frames after such an interval never become the reference (they have no features); those
// that would have are counted (late_references). Where none was late, the trajectory is exactly the
// one with Arc* on every interval: the corners of tracking-only frames are never read.
TEST(RunPipeline, CornersAheadOnlyChangeTrackingFramesCorners) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "all", {"--set", "/pipeline/keyframe/corner_ahead_ratio=0"}).exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "ahead", {"--set", "/pipeline/keyframe/corner_ahead_ratio=0.75"}).exit_code, 0);
  const Json m = Json::parse(test::slurp(tmp / "ahead/metrics.json"));
  const auto without = m["counts"]["frames_without_corners"].get<int>();
  const auto late = m["counts"]["late_references"].get<int>();
  EXPECT_GT(without, m["counts"]["estimates"].get<int>() / 5) << "Arc* was hardly ever skipped";
  EXPECT_EQ(Json::parse(test::slurp(tmp / "all/metrics.json"))["counts"]["frames_without_corners"].get<int>(), 0);
  int zero_corner_frames = 0;
  for (const Json& e : test::estimate_lines(tmp / "ahead")) {
    if (e["corners_left"].get<int>() != 0) continue;
    ++zero_corner_frames;
    EXPECT_FALSE(e["reference"].get<bool>()) << e.dump();
  }
  EXPECT_EQ(zero_corner_frames, without);
  if (late == 0) {
    EXPECT_EQ(test::slurp(tmp / "ahead/trajectory.tum"), test::slurp(tmp / "all/trajectory.tum"));
  }
}

// Failure path (README "Failures"): with an inlier requirement that many first attempts miss,
// every failed frame is recovered, bridged or lost; the counts in metrics.json are those of
// estimates.jsonl; a frame bridged across a kept reference (no reference itself) lies on the SE3
// geodesic between the poses on both sides, at its time; recovered frames met the retry's own
// inlier requirement.
TEST(RunPipeline, FailedFramesAreRecoveredOrBridgedBetweenMeasuredPoses) {
  test::TempDir tmp;
  const std::vector<std::string> strict = failing_args();
  ASSERT_EQ(run(mvsec_sequence(), tmp / "r", strict).exit_code, 0);
  std::vector<std::string> no_retry = strict;
  no_retry.insert(no_retry.end(), {"--set", "/pipeline/recovery/enabled=false"});
  ASSERT_EQ(run(mvsec_sequence(), tmp / "b", no_retry).exit_code, 0);

  const std::vector<Json> recovered_run = test::estimate_lines(tmp / "r");
  int recovered = 0;
  for (const Json& e : recovered_run) {
    if (e["recovery"] != "recovered") continue;
    ++recovered;
    EXPECT_EQ(e["status"], "ok");
    EXPECT_GE(e["inliers"].get<int>(), 10);
  }
  EXPECT_GT(recovered, 0);
  EXPECT_EQ(Json::parse(test::slurp(tmp / "r/metrics.json"))["counts"]["intervals_recovered"].get<int>(), recovered);

  const std::vector<Json> lines = test::estimate_lines(tmp / "b");
  const io::Trajectory traj = io::read_tum(tmp / "b/trajectory.tum");
  ASSERT_EQ(traj.size(), lines.size());
  std::map<std::string, int> counted;
  int checked = 0;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string recovery = lines[i]["recovery"];
    ++counted[recovery];
    const bool failed = lines[i]["status"].get<std::string>().rfind("failed:", 0) == 0;
    EXPECT_EQ(failed, recovery == "bridged" || recovery == "interpolated" || recovery == "extrapolated" ||
                          recovery == "lost" || recovery == "quiet")
        << lines[i].dump();
    if (recovery != "bridged" || lines[i]["reference"].get<bool>() || i == 0) continue;
    // The gap: [a, b] with a the last frame before it and b the measured frame after it.
    std::size_t a = i;
    while (a > 0 && lines[a]["recovery"] == "bridged") --a;
    std::size_t b = i;
    while (b + 1 < lines.size() && lines[b]["recovery"] == "bridged") ++b;
    ASSERT_EQ(lines[b]["status"], "ok") << "a bridge ends at a measured frame";
    const double s =
        static_cast<double>(traj.t_ns[i] - traj.t_ns[a]) / static_cast<double>(traj.t_ns[b] - traj.t_ns[a]);
    const SE3 expected = traj.poses[a] * SE3::exp(s * (traj.poses[a].inverse() * traj.poses[b]).log());
    EXPECT_LT((expected.translation() - traj.poses[i].translation()).norm(), 1e-6) << lines[i].dump();
    ++checked;
  }
  EXPECT_GT(checked, 0) << "no bridged frame";
  const Json counts = Json::parse(test::slurp(tmp / "b/metrics.json"))["counts"];
  EXPECT_EQ(counts["intervals_recovered"].get<int>(), 0);
  EXPECT_EQ(counts["intervals_bridged"].get<int>(), counted["bridged"]);
  EXPECT_EQ(counts["intervals_interpolated"].get<int>(), counted["interpolated"]);
  EXPECT_EQ(counts["intervals_extrapolated"].get<int>(), counted["extrapolated"]);
  EXPECT_EQ(counts["intervals_lost"].get<int>(), counted["lost"]);
  EXPECT_EQ(counts["intervals_quiet"].get<int>(), counted["quiet"]);
}

// A gap whose reference changed (here after every second failed frame: max_bridge_frames 2) is
// measured by no estimate: its motion up to the new reference r is the mean of the velocity measured
// just before it and the one measured from r to the next measured frame k; its frames up to r lie on
// the geodesic from the last measured pose to r, those kept against r on the geodesic from r to k.
TEST(RunPipeline, GapsWithoutAMeasurementAcrossAreInterpolatedFromBothSides) {
  test::TempDir tmp;
  const std::vector<std::string> args =
      failing_args({"--set", "/pipeline/recovery/enabled=false", "--set", "/pipeline/recovery/max_bridge_frames=2"});
  ASSERT_EQ(run(mvsec_sequence(), tmp / "i", args).exit_code, 0);
  const std::vector<Json> lines = test::estimate_lines(tmp / "i");
  const io::Trajectory traj = io::read_tum(tmp / "i/trajectory.tum");
  ASSERT_EQ(traj.size(), lines.size());
  const auto failed = [&](std::size_t i) { return lines[i]["status"].get<std::string>().rfind("failed:", 0) == 0; };
  const auto ok = [&](std::size_t i) { return lines[i]["status"] == "ok"; };
  const auto t = [&](std::size_t i) { return static_cast<double>(traj.t_ns[i]); };
  const auto expect_on_geodesic = [&](std::size_t i, std::size_t a, std::size_t b) {
    const double s = (t(i) - t(a)) / (t(b) - t(a));
    const SE3 expected = traj.poses[a] * SE3::exp(s * (traj.poses[a].inverse() * traj.poses[b]).log());
    EXPECT_LT((expected.translation() - traj.poses[i].translation()).norm(), 1e-5) << lines[i].dump();
  };
  int gaps = 0, velocity_checks = 0;
  for (std::size_t g0 = 2; g0 < lines.size(); ++g0) {
    if (!failed(g0) || failed(g0 - 1)) continue;
    std::size_t k = g0;
    while (k < lines.size() && failed(k)) ++k;
    if (k == lines.size() || !ok(k)) continue;
    std::size_t r = g0;  // the gap's last interpolated frame: its reference when k was measured
    bool resolved = true;
    for (std::size_t i = g0; i < k; ++i) {
      const std::string recovery = lines[i]["recovery"];
      if (recovery == "interpolated") r = i;
      resolved = resolved && (recovery == "interpolated" || recovery == "bridged");
    }
    if (!resolved || lines[r]["recovery"] != "interpolated") continue;
    ++gaps;
    EXPECT_TRUE(lines[r]["reference"].get<bool>()) << lines[r].dump();
    const std::size_t a = g0 - 1;
    for (std::size_t i = g0; i < k; ++i) {
      EXPECT_EQ(lines[i]["recovery"], i <= r ? "interpolated" : "bridged") << lines[i].dump();
      if (i < r) expect_on_geodesic(i, a, r);
      if (i > r) expect_on_geodesic(i, r, k);
    }
    if (!ok(a) || !ok(a - 1)) continue;
    // The velocity before: the motion from a - 1 to a; after: from r to k.
    const Vec6 before = (traj.poses[a - 1].inverse() * traj.poses[a]).log() / (t(a) - t(a - 1));
    const Vec6 after = (traj.poses[r].inverse() * traj.poses[k]).log() / (t(k) - t(r));
    const SE3 expected = traj.poses[a] * SE3::exp(0.5 * (t(r) - t(a)) * (before + after));
    EXPECT_LT((expected.translation() - traj.poses[r].translation()).norm(), 1e-5) << lines[r].dump();
    ++velocity_checks;
  }
  EXPECT_GT(gaps, 0) << "no interpolated gap";
  EXPECT_GT(velocity_checks, 0);
}

// A gap that a quiet interval ends (here the failure just before the hover, whose intervals hold the
// pose) is not lost: the quiet interval says the image stood still, so the gap's motion slows from
// the velocity measured before it to none at the quiet frame, at a constant rate.
TEST(RunPipeline, GapsEndedByAQuietIntervalSlowToAStop) {
  test::TempDir tmp;
  const std::vector<std::string> args = failing_args({"--set", "/pipeline/recovery/enabled=false"});
  ASSERT_EQ(run(mvsec_sequence(), tmp / "q", args).exit_code, 0);
  const std::vector<Json> lines = test::estimate_lines(tmp / "q");
  const io::Trajectory traj = io::read_tum(tmp / "q/trajectory.tum");
  ASSERT_EQ(traj.size(), lines.size());
  const auto failed = [&](std::size_t i) { return lines[i]["status"].get<std::string>().rfind("failed:", 0) == 0; };
  const auto quiet = [&](std::size_t i) { return lines[i]["status"] == "held" || lines[i]["recovery"] == "quiet"; };
  const auto t = [&](std::size_t i) { return static_cast<double>(traj.t_ns[i]); };
  int gaps = 0;
  for (std::size_t g0 = 2; g0 < lines.size(); ++g0) {
    const std::size_t a = g0 - 1;
    if (!failed(g0) || lines[a]["status"] != "ok" || lines[a - 1]["status"] != "ok") continue;
    std::size_t k = g0;
    while (k < lines.size() && failed(k) && !quiet(k)) ++k;
    if (k == lines.size() || !quiet(k)) continue;
    ++gaps;
    const Vec6 before = (traj.poses[a - 1].inverse() * traj.poses[a]).log() / (t(a) - t(a - 1));
    const double span = t(k) - t(a);
    const auto expected = [&](std::size_t i) {
      const double tau = t(i) - t(a);
      return traj.poses[a] * SE3::exp((tau - 0.5 * tau * tau / span) * before);
    };
    for (std::size_t i = g0; i <= k; ++i) {
      if (i < k) {
        EXPECT_EQ(lines[i]["recovery"], "interpolated") << lines[i].dump();
      }
      EXPECT_LT((expected(i).translation() - traj.poses[i].translation()).norm(), 1e-5) << lines[i].dump();
    }
    EXPECT_GT(before.head<3>().norm() * span, 1e-4) << "the gap's motion is not nil";
  }
  EXPECT_GT(gaps, 0) << "no gap ended by a quiet interval";
  EXPECT_EQ(Json::parse(test::slurp(tmp / "q/metrics.json"))["counts"]["intervals_lost"].get<int>(), 0);
}

// Failures on sensor noise (here the hover's, tried once min_events lets its intervals be estimated)
// followed by failures of the scene's: the first stay quiet, their pose held; the others make a new
// gap that starts from rest at the last quiet frame and is interpolated, not lost.
TEST(RunPipeline, FailuresAfterQuietOnesStartAGapFromRest) {
  test::TempDir tmp;
  const std::vector<std::string> args =
      failing_args({"--set", "/pipeline/recovery/enabled=false", "--set", "/pipeline/trigger/min_events=1000"});
  ASSERT_EQ(run(mvsec_sequence(), tmp / "s", args).exit_code, 0);
  const std::vector<Json> lines = test::estimate_lines(tmp / "s");
  const io::Trajectory traj = io::read_tum(tmp / "s/trajectory.tum");
  ASSERT_EQ(traj.size(), lines.size());
  const auto failed = [&](std::size_t i) { return lines[i]["status"].get<std::string>().rfind("failed:", 0) == 0; };
  const auto quiet = [&](std::size_t i) { return failed(i) && lines[i]["recovery"] == "quiet"; };
  const auto t = [&](std::size_t i) { return static_cast<double>(traj.t_ns[i]); };
  int gaps = 0;
  for (std::size_t q = 1; q + 1 < lines.size(); ++q) {
    if (!quiet(q) || !failed(q + 1) || quiet(q + 1)) continue;
    std::size_t k = q + 1;
    while (k < lines.size() && failed(k) && !quiet(k)) ++k;
    if (k == lines.size() || lines[k]["status"] != "ok") continue;
    ++gaps;
    // The quiet frames hold one pose (the first's: a gap of the scene's failures before them ends there).
    std::size_t a = q;
    while (a > 0 && quiet(a - 1)) --a;
    for (std::size_t i = a + 1; i <= q; ++i) {
      EXPECT_LT((traj.poses[i].translation() - traj.poses[a].translation()).norm(), 1e-9) << lines[i].dump();
    }
    // The new gap: its last interpolated frame r (the reference k was measured against) lies where the
    // mean of no velocity and the velocity after it takes it from q; the frames before r on the way.
    std::size_t r = q + 1;
    for (std::size_t i = q + 1; i < k; ++i) {
      const std::string recovery = lines[i]["recovery"];
      EXPECT_TRUE(recovery == "interpolated" || recovery == "bridged") << lines[i].dump();
      if (recovery == "interpolated") r = i;
    }
    ASSERT_EQ(lines[r]["recovery"], "interpolated") << lines[r].dump();
    const Vec6 after = (traj.poses[r].inverse() * traj.poses[k]).log() / (t(k) - t(r));
    const SE3 expected_r = traj.poses[q] * SE3::exp(0.5 * (t(r) - t(q)) * after);
    EXPECT_LT((expected_r.translation() - traj.poses[r].translation()).norm(), 1e-5) << lines[r].dump();
    for (std::size_t i = q + 1; i < r; ++i) {
      const double f = (t(i) - t(q)) / (t(r) - t(q));
      const SE3 expected = traj.poses[q] * SE3::exp(f * (traj.poses[q].inverse() * traj.poses[r]).log());
      EXPECT_LT((expected.translation() - traj.poses[i].translation()).norm(), 1e-5) << lines[i].dump();
    }
    EXPECT_GT((traj.poses[k].translation() - traj.poses[q].translation()).norm(), 1e-4) << "the gap is not nil";
  }
  EXPECT_GT(gaps, 0) << "no failure of the scene's after quiet ones";
  EXPECT_EQ(Json::parse(test::slurp(tmp / "s/metrics.json"))["counts"]["intervals_lost"].get<int>(), 0);
}

// A gap still open when the stream ends (here the window stops in the failure before the hover) goes
// on at the velocity measured before it: nothing after it can measure it.
TEST(RunPipeline, AGapAtTheEndOfTheStreamIsExtrapolated) {
  test::TempDir tmp;
  const std::vector<std::string> args =
      failing_args({"--set", "/pipeline/recovery/enabled=false", "--set", "/input/window/duration_s=0.85"});
  ASSERT_EQ(run(mvsec_sequence(), tmp / "e", args).exit_code, 0);
  const std::vector<Json> lines = test::estimate_lines(tmp / "e");
  const io::Trajectory traj = io::read_tum(tmp / "e/trajectory.tum");
  ASSERT_EQ(traj.size(), lines.size());
  std::size_t g0 = lines.size();
  while (g0 > 0 && lines[g0 - 1]["status"].get<std::string>().rfind("failed:", 0) == 0) --g0;
  ASSERT_LT(g0, lines.size()) << "the stream does not end in a gap";
  ASSERT_GE(g0, 2U);
  const std::size_t a = g0 - 1;
  ASSERT_EQ(lines[a]["status"], "ok");
  ASSERT_EQ(lines[a - 1]["status"], "ok");
  const auto t = [&](std::size_t i) { return static_cast<double>(traj.t_ns[i]); };
  const Vec6 before = (traj.poses[a - 1].inverse() * traj.poses[a]).log() / (t(a) - t(a - 1));
  for (std::size_t i = g0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i]["recovery"], "extrapolated") << lines[i].dump();
    const SE3 expected = traj.poses[a] * SE3::exp((t(i) - t(a)) * before);
    EXPECT_LT((expected.translation() - traj.poses[i].translation()).norm(), 1e-5) << lines[i].dump();
    EXPECT_GT((traj.poses[a].translation() - traj.poses[i].translation()).norm(), 1e-4) << "the pose moved on";
  }
  const Json counts = Json::parse(test::slurp(tmp / "e/metrics.json"))["counts"];
  EXPECT_EQ(counts["intervals_extrapolated"].get<std::size_t>(), lines.size() - g0);
  EXPECT_EQ(counts["intervals_lost"].get<int>(), 0);
}

// /pipeline/trigger/failure_interval_scale: after k failures in a row (not sensor noise) the interval
// is at most max_interval_us * scale^k, not below min_interval_us; at 1 the failures keep theirs.
TEST(RunPipeline, FailuresShortenTheNextInterval) {
  test::TempDir tmp;
  const std::vector<std::string> strict = failing_args({"--set", "/pipeline/recovery/enabled=false"});
  const auto longest_after_failures = [&](const std::string& scale, const std::string& name) {
    std::vector<std::string> args = strict;
    args.insert(args.end(), {"--set", "/pipeline/trigger/failure_interval_scale=" + scale});
    EXPECT_EQ(run(mvsec_sequence(), tmp / name, args).exit_code, 0);
    const std::vector<Json> lines = test::estimate_lines(tmp / name);
    // The largest ratio of an interval to max_interval_us * 0.5^k, k the failures in a row before it.
    double worst = 0.0;
    int run_length = 0, checked = 0;
    for (std::size_t i = 1; i < lines.size(); ++i) {
      if (run_length >= 2) {
        const double dt =
            static_cast<double>(lines[i]["t_us"].get<std::int64_t>() - lines[i - 1]["t_us"].get<std::int64_t>());
        worst = std::max(worst, dt / std::max(10'000.0, 100'000.0 * std::pow(0.5, run_length)));
        ++checked;
      }
      const bool failed = lines[i]["status"].get<std::string>().rfind("failed:", 0) == 0;
      run_length = failed && lines[i]["recovery"] != "quiet" ? run_length + 1 : 0;
    }
    EXPECT_GT(checked, 0) << "no run of failures";
    return worst;
  };
  EXPECT_LE(longest_after_failures("0.5", "half"), 1.0 + 1e-9);
  EXPECT_GT(longest_after_failures("1", "off"), 1.5);
}

TEST(RunPipeline, DsecLayoutRuns) {
  test::TempDir tmp;
  const fs::path seq = test::ensure_sim_sequence("tiny_dsec", 1.0, 7, "dsec");
  const auto r = run(seq, tmp / "out", {}, kDsecConfig);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Json m = Json::parse(test::slurp(tmp / "out/metrics.json"));
  EXPECT_EQ(m["input"]["kind"], "dsec");
  EXPECT_GT(m["counts"]["ok"].get<int>(), 0);
}

// A right camera turned by ~0.5 deg about its centre is in the written calibration, so the reader's
// rectification absorbs it: the run tracks as on the unrotated rig (same seed, same scene and motion).
TEST(RunPipeline, RotatedRightCameraIsRectifiedAway) {
  test::TempDir tmp;
  { std::ofstream(tmp / "rot.json") << R"({"rig": {"right_rotation_deg": [0.2, 0.4, -0.2]}})"; }
  const auto sim =
      test::run_cli({"simulate", "--preset", "tiny_mvsec", "--duration", "2", "--seed", "7", "--format", "mvsec",
                     "--options", (tmp / "rot.json").string(), "--output", (tmp / "seq").string(), "--quiet"});
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  ASSERT_EQ(run(tmp / "seq", tmp / "rot").exit_code, 0);
  ASSERT_EQ(run(mvsec_sequence(), tmp / "plain").exit_code, 0);
  const Json rot = Json::parse(test::slurp(tmp / "rot/metrics.json"));
  const Json plain = Json::parse(test::slurp(tmp / "plain/metrics.json"));
  EXPECT_GE(rot["counts"]["ok"].get<double>(), 0.8 * plain["counts"]["ok"].get<double>());
  EXPECT_GE(rot["counts"]["stereo_matches"].get<double>(), 0.8 * plain["counts"]["stereo_matches"].get<double>());
  EXPECT_LT(rot["evaluation"]["ate"]["trans_rmse_m"].get<double>(),
            2.0 * plain["evaluation"]["ate"]["trans_rmse_m"].get<double>() + 0.01);
}

TEST(RunPipeline, NoEvalSkipsTheEvaluation) {
  test::TempDir tmp;
  ASSERT_EQ(run(mvsec_sequence(), tmp / "out", {"--no-eval"}).exit_code, 0);
  const Json m = Json::parse(test::slurp(tmp / "out/metrics.json"));
  EXPECT_TRUE(m["evaluation"].contains("skipped"));
}

TEST(RunPipeline, MissingInputIsExitCode3) {
  test::TempDir tmp;
  const auto r = run(tmp / "does_not_exist", tmp / "out");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, HasSubstr("does_not_exist"));
  EXPECT_FALSE(fs::exists(tmp / "out")) << "the output directory it created is left behind";
}

TEST(RunPipeline, NoValidPoseIsExitCode4) {
  test::TempDir tmp;
  // One estimate per 10^9 events: only the world anchor, never a motion.
  const auto r = run(mvsec_sequence(), tmp / "out",
                     {"--set", "/pipeline/trigger/events_per_estimate=1000000000", "--set",
                      "/pipeline/trigger/max_interval_us=100000000"});
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_TRUE(fs::exists(tmp / "out/metrics.json"));
}

}  // namespace
}  // namespace esvo
