// `run --debug-frames`: the pictures of the chosen estimates on a simulated MVSEC-layout sequence,
// the snapshots behind them (in-process, through a recording FrameObserver), and that observing
// changes no output.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "esvo/app/debug_frames.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/pipeline/frame_observer.hpp"
#include "esvo/pipeline/odometry.hpp"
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
// The tiny sequence fails one estimate (at a quiet interval); more inliers required make several fail
// (and without the recovery attempt, which needs fewer, they stay failed).
const char* const kSomeFailSet = "/estimation/ransac/min_inliers=200";
const std::vector<std::string> kSomeFail = {"--set", kSomeFailSet, "--set", "/pipeline/recovery/enabled=false"};

fs::path sequence() { return test::ensure_sim_sequence("tiny_mvsec", 2.0, 7, "mvsec"); }

test::CliResult run(const fs::path& out, std::vector<std::string> extra) {
  std::vector<std::string> args{"run",      "--config",   kMvsecConfig, "--input", sequence().string(),
                                "--output", out.string(), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return test::run_cli(args);
}

TEST(RunDebugFrames, WritesAPictureOfEachChosenEstimateAndChangesNoOutput) {
  test::TempDir tmp;
  std::vector<std::string> with = kSomeFail;
  with.insert(with.end(), {"--debug-frames", "3,failed"});
  const auto r = run(tmp / "with", with);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_EQ(run(tmp / "without", kSomeFail).exit_code, 0);

  // Observing changes nothing: the same trajectory, estimates and metrics (config_hash included).
  for (const char* f : {"trajectory.tum", "estimates.jsonl", "config.resolved.json"}) {
    EXPECT_EQ(test::slurp(tmp / "with" / f), test::slurp(tmp / "without" / f)) << f;
  }
  Json a = Json::parse(test::slurp(tmp / "with/metrics.json"));
  Json b = Json::parse(test::slurp(tmp / "without/metrics.json"));
  for (const char* k : {"throughput", "timing", "provenance"}) {
    a.erase(k);
    b.erase(k);
  }
  EXPECT_EQ(a, b);

  // One PNG and one JSON per chosen estimate: index 3 and every failed one, named by the 6-digit index.
  const std::vector<Json> lines = test::estimate_lines(tmp / "with");
  std::set<std::string> expected;
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i == 3 || lines[i]["status"].get<std::string>().starts_with("failed")) {
      expected.insert(fmt::format("{:06d}.png", i));
      expected.insert(fmt::format("{:06d}.json", i));
      chosen.push_back(i);
    }
  }
  ASSERT_GE(chosen.size(), 3U) << "the test wants failed estimates besides index 3";
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(tmp / "with/debug_frames")) files.insert(e.path().filename().string());
  EXPECT_EQ(files, expected);
  EXPECT_FALSE(fs::exists(tmp / "without/debug_frames"));
  // The JSON holds what estimates.jsonl counts: the circular matches and the inliers of that estimate.
  for (const std::size_t i : chosen) {
    const Json j = Json::parse(test::slurp(tmp / "with/debug_frames" / fmt::format("{:06d}.json", i)));
    EXPECT_EQ(j["estimate_index"], i);
    EXPECT_EQ(j["t_us"], lines[i]["t_us"]);
    EXPECT_EQ(j["status"], lines[i]["status"]);
    EXPECT_LT(j["reference_t_us"].get<std::int64_t>(), j["t_us"].get<std::int64_t>());
    EXPECT_EQ(j["quads"].size(), lines[i]["circular_matches"].get<std::size_t>()) << i;
    EXPECT_EQ(j["inliers"].size(), lines[i]["inliers"].get<std::size_t>()) << i;
    EXPECT_EQ(j["T_cur_ref_estimate"].is_null(), lines[i]["status"] != "ok") << i;
  }

  config::RunConfig cfg = config::load_run_config(kMvsecConfig);
  cfg.input.path = sequence().string();
  const io::OpenedSequence seq = io::open_sequence(cfg.input);
  const app::ImageSize size = app::debug_frame_size(seq.rig.rect_size.width_px, seq.rig.rect_size.height_px);
  for (const std::size_t i : chosen) {
    const std::string f = fmt::format("{:06d}.png", i);
    const cv::Mat img = cv::imread((tmp / "with/debug_frames" / f).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(img.empty()) << f;
    EXPECT_EQ(img.cols, size.width) << f;
    EXPECT_EQ(img.rows, size.height) << f;
  }
}

TEST(RunDebugFrames, BadSpecIsAUsageErrorNamingTheOption) {
  test::TempDir tmp;
  const auto r = run(tmp / "out", {"--debug-frames", "4-2"});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("--debug-frames"));
  EXPECT_THAT(r.err, HasSubstr("ends before it starts"));
  EXPECT_FALSE(fs::exists(tmp / "out")) << "a usage error creates no output directory";
}

// Keeps every snapshot it is given.
class Recorder final : public pipeline::FrameObserver {
 public:
  explicit Recorder(app::DebugFrameSpec spec) : spec_(std::move(spec)) {}
  bool wants(std::uint64_t index) override { return spec_.contains(index); }
  bool wants_failed() override { return spec_.failed; }
  void on_frame(const pipeline::FrameSnapshot& s) override { snapshots.push_back(s); }
  std::vector<pipeline::FrameSnapshot> snapshots;

 private:
  app::DebugFrameSpec spec_;
};

std::vector<pipeline::EstimateRecord> run_in_process(const config::RunConfig& cfg, pipeline::FrameObserver* observer) {
  const io::OpenedSequence seq = io::open_sequence(cfg.input);
  const auto lut = [&](const std::optional<RectificationLut>& map, const CameraModel& raw, const SO3& R) {
    return map ? *map : RectificationLut(raw, R, seq.rig.K_rect, seq.rig.rect_size);
  };
  pipeline::VisualOdometry vo(seq.rig, lut(seq.left_map, seq.rig.left, seq.rig.R_rect_left),
                              lut(seq.right_map, seq.rig.right, seq.rig.R_rect_right), cfg.frontend, cfg.estimation,
                              cfg.pipeline, cfg.random_seed);
  vo.set_frame_observer(observer);
  std::vector<pipeline::EstimateRecord> records;
  io::ChunkCursor cursor(*seq.source, cfg.input.read_chunk_us, seq.window);
  StereoEventChunk chunk;
  while (cursor.next(&chunk)) vo.process(chunk, &records);
  vo.finish(seq.window.end_us, &records);
  return records;
}

// The snapshots hold what the estimate saw: its record, the quads and inliers it counted, time surfaces
// of the rectified size with values in [0, 1], and for ok estimates an estimate under which every
// inlier's reference projects within the inlier threshold of where it was measured.
TEST(RunDebugFrames, SnapshotsAgreeWithTheEstimates) {
  config::RunConfig cfg = config::load_run_config(kMvsecConfig, {kSomeFailSet});
  cfg.input.path = sequence().string();
  const std::vector<pipeline::EstimateRecord> plain = run_in_process(cfg, nullptr);
  Recorder recorder(app::parse_debug_frame_spec("2-12,failed"));
  const std::vector<pipeline::EstimateRecord> observed = run_in_process(cfg, &recorder);
  ASSERT_EQ(plain.size(), observed.size());
  std::set<std::uint64_t> expected;
  for (std::size_t i = 0; i < plain.size(); ++i) {
    EXPECT_EQ(plain[i].status, observed[i].status) << i;
    EXPECT_EQ(plain[i].T_world_rect.matrix(), observed[i].T_world_rect.matrix()) << i;
    if ((i >= 2 && i <= 12) || plain[i].kind == pipeline::EstimateKind::Failed) expected.insert(i);
  }
  std::set<std::uint64_t> got;
  int ok_checked = 0;
  for (const pipeline::FrameSnapshot& s : recorder.snapshots) {
    got.insert(s.estimate_index);
    ASSERT_LT(s.estimate_index, plain.size());
    const pipeline::EstimateRecord& rec = plain[s.estimate_index];
    EXPECT_EQ(s.record.t_us, rec.t_us);
    EXPECT_EQ(s.record.status, rec.status);
    EXPECT_EQ(s.quads.size(), rec.circular_matches);
    EXPECT_EQ(s.inliers.size(), rec.inliers);
    for (const pipeline::SurfaceImage* img : {&s.surface_left, &s.surface_right}) {
      ASSERT_EQ(img->values.size(), static_cast<std::size_t>(img->width) * static_cast<std::size_t>(img->height));
      EXPECT_GT(img->width, 0);
      EXPECT_TRUE(std::all_of(img->values.begin(), img->values.end(), [](float v) { return v >= 0.0F && v <= 1.0F; }));
      EXPECT_TRUE(std::any_of(img->values.begin(), img->values.end(), [](float v) { return v > 0.0F; }));
    }
    if (s.record.kind != pipeline::EstimateKind::Ok) {
      EXPECT_FALSE(s.T_cur_ref_estimate.has_value());
      continue;
    }
    EXPECT_FALSE(s.reference.empty());
    ASSERT_TRUE(s.T_cur_ref_estimate.has_value());
    // A recovered estimate counted its inliers with the recovery attempt's wider gate.
    const double threshold =
        rec.recovery == pipeline::Recovery::Recovered
            ? std::max(cfg.estimation.ransac.inlier_threshold_px, cfg.pipeline.recovery.inlier_threshold_px)
            : cfg.estimation.ransac.inlier_threshold_px;
    // The joint refinement moves the motion a little after the inliers were fixed (motion_estimator.hpp,
    // step 4): nearly all stay within the threshold, none goes far.
    std::size_t within = 0;
    for (const std::uint32_t i : s.inliers) {
      const QuadMatch& q = s.quads[i];
      const auto p = pipeline::project_reference({q.prev_left, q.prev_right}, s.camera, *s.T_cur_ref_estimate);
      ASSERT_TRUE(p.has_value());
      const double error = (*p - q.cur_left).norm();
      if (error < threshold) ++within;
      EXPECT_LT(error, 1.5 * threshold) << "estimate " << s.estimate_index << " quad " << i;
    }
    EXPECT_GE(static_cast<double>(within), 0.95 * static_cast<double>(s.inliers.size())) << s.estimate_index;
    ++ok_checked;
  }
  EXPECT_EQ(got, expected);
  EXPECT_GT(ok_checked, 3);
}

}  // namespace
}  // namespace esvo
