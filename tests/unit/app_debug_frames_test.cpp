// App: the --debug-frames SPEC grammar, the picture of a synthetic frame (its size, what is drawn
// where) and the writer's files, without running a sequence.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "esvo/app/debug_frames.hpp"
#include "esvo/common/error.hpp"
#include "support/temp_dir.hpp"

namespace esvo::app {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

TEST(DebugFrameSpec, IndicesRangesAndFailed) {
  const DebugFrameSpec a = parse_debug_frame_spec("12,40-45");
  EXPECT_FALSE(a.failed);
  for (const std::uint64_t i : {12, 40, 41, 45}) EXPECT_TRUE(a.contains(i)) << i;
  for (const std::uint64_t i : {0, 11, 13, 39, 46}) EXPECT_FALSE(a.contains(i)) << i;

  const DebugFrameSpec b = parse_debug_frame_spec("failed");
  EXPECT_TRUE(b.failed);
  EXPECT_FALSE(b.contains(0));

  const DebugFrameSpec c = parse_debug_frame_spec("failed, 100 ,7-7");
  EXPECT_TRUE(c.failed);
  EXPECT_TRUE(c.contains(100));
  EXPECT_TRUE(c.contains(7));
  EXPECT_FALSE(c.contains(8));
  EXPECT_TRUE(parse_debug_frame_spec("0").contains(0));
}

TEST(DebugFrameSpec, BadSpecNamesTheOptionAndWhatWasExpected) {
  for (const char* bad : {"", "x", "12,", ",3", "1,,2", "5-3", "-3", "3-", "3-x", "failedx", "Failed", "1.5", "+2",
                          "99999999999999999999999", "1 2"}) {
    try {
      (void)parse_debug_frame_spec(bad);
      ADD_FAILURE() << "accepted \"" << bad << "\"";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.source(), "--debug-frames");
      EXPECT_THAT(e.what(), HasSubstr("--debug-frames"));
      EXPECT_THAT(e.what(), HasSubstr("expected comma-separated estimate indices"));
      EXPECT_THAT(e.what(), HasSubstr(std::string("\"") + bad + "\""));
    }
  }
}

// A 60 x 40 frame: a dark left surface and a bright right one, one reference feature with its quad
// (an inlier, also the sample), an estimate.
pipeline::FrameSnapshot synthetic_snapshot() {
  pipeline::FrameSnapshot s;
  s.estimate_index = 7;
  s.record.t_us = 1'500'000;
  s.record.status = "ok";
  s.record.inliers = 1;
  s.record.circular_matches = 1;
  s.record.samples = {{0, 0, 0}};
  s.camera = {50.0, 30.0, 20.0, 0.1};
  for (pipeline::SurfaceImage* img : {&s.surface_left, &s.surface_right}) {
    img->width = 60;
    img->height = 40;
    img->values.assign(60 * 40, img == &s.surface_left ? 0.0F : 1.0F);
  }
  s.reference = {{Vec2(20.0, 20.0), Vec2(15.0, 20.0)}};
  QuadMatch q;
  q.prev_left = Vec2(20.0, 20.0);
  q.prev_right = Vec2(15.0, 20.0);
  q.cur_left = Vec2(30.0, 20.0);
  q.cur_right = Vec2(25.0, 20.0);
  s.quads = {q};
  s.inliers = {0};
  s.T_cur_ref_estimate = SE3();
  return s;
}

TEST(DebugFramePicture, HasTheDocumentedSizeAndDrawsTheQuadsOnTheSurfaces) {
  const pipeline::FrameSnapshot s = synthetic_snapshot();
  const std::vector<unsigned char> png = render_debug_frame_png(s);
  const cv::Mat img = cv::imdecode(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty());
  const ImageSize size = debug_frame_size(60, 40);
  EXPECT_EQ(img.cols, size.width);
  EXPECT_EQ(img.rows, size.height);
  // Two panels side by side, each scaled by the same integer factor, below the text header.
  const int scale = (size.width - 8) / 120;
  ASSERT_GE(scale, 1);
  const int y0 = size.height - 26 - 40 * scale;
  const auto px = [&](int x, int y) { return img.at<cv::Vec3b>(y, x); };
  // Left surface (0) far from any drawing is black; the right one (1) white.
  EXPECT_EQ(px(2 * scale, y0 + 2 * scale), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(px(60 * scale + 8 + 55 * scale, y0 + 2 * scale), cv::Vec3b(255, 255, 255));
  // The inlier's measured flow (green) halfway between its previous and current left positions.
  const cv::Vec3b mid = px(static_cast<int>(25.5 * scale), static_cast<int>(y0 + 20.5 * scale));
  EXPECT_GT(mid[1], 150) << mid;
  EXPECT_LT(mid[2], 120) << mid;
}

TEST(DebugFrameWriter, WritesTheChosenFramesAtomicallyAndCreatesTheDirectoryOnDemand) {
  test::TempDir tmp;
  DebugFrameWriter writer(parse_debug_frame_spec("7,9-10"), tmp / "frames", SO3());
  EXPECT_TRUE(writer.wants(7));
  EXPECT_FALSE(writer.wants(8));
  EXPECT_FALSE(writer.wants_failed());
  EXPECT_FALSE(fs::exists(tmp / "frames")) << "no picture yet, no directory";
  writer.on_frame(synthetic_snapshot());
  EXPECT_EQ(writer.written(), 1U);
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(tmp / "frames")) files.push_back(e.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"000007.json", "000007.png"}));
  EXPECT_FALSE(cv::imread((tmp / "frames/000007.png").string()).empty());
}

TEST(DebugFrameJson, HoldsTheNumbersBehindThePicture) {
  pipeline::FrameSnapshot s = synthetic_snapshot();
  s.reference_t_us = 1'400'000;
  s.T_cur_ref_prior = SE3(SO3::exp(Vec3(0.0, 0.1, 0.0)), Vec3(0.5, 0.0, 0.0));
  const SO3 R_rect_raw = SO3::exp(Vec3(0.01, 0.0, 0.0));
  const nlohmann::json j = nlohmann::json::parse(debug_frame_json(s, R_rect_raw));
  EXPECT_EQ(j["schema_version"], 1);
  EXPECT_EQ(j["estimate_index"], 7);
  EXPECT_EQ(j["t_us"], 1'500'000);
  EXPECT_EQ(j["reference_t_us"], 1'400'000);
  EXPECT_EQ(j["status"], "ok");
  EXPECT_EQ(j["camera"]["f"], 50.0);
  EXPECT_EQ(j["camera"]["baseline_m"], 0.1);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(j["R_rect_raw"][r][c].get<double>(), R_rect_raw.matrix()(r, c));
      EXPECT_EQ(j["T_cur_ref_prior"]["R"][r][c].get<double>(), s.T_cur_ref_prior.rotation_matrix()(r, c));
    }
  }
  EXPECT_EQ(j["T_cur_ref_prior"]["t"], nlohmann::json({0.5, 0.0, 0.0}));
  EXPECT_EQ(j["T_cur_ref_estimate"]["t"], nlohmann::json({0.0, 0.0, 0.0}));
  ASSERT_EQ(j["quads"].size(), 1U);
  EXPECT_EQ(j["quads"][0], nlohmann::json({20.0, 20.0, 15.0, 20.0, 30.0, 20.0, 25.0, 20.0}));
  EXPECT_EQ(j["quad_columns"].size(), 8U);
  EXPECT_EQ(j["inliers"], nlohmann::json({0}));
  // A failed estimate has no estimated motion.
  s.T_cur_ref_estimate.reset();
  EXPECT_TRUE(nlohmann::json::parse(debug_frame_json(s, R_rect_raw))["T_cur_ref_estimate"].is_null());
}

}  // namespace
}  // namespace esvo::app
