// Discovery, precedence and selection (open_sequence), and `esvo-cli info` on MVSEC and DSEC layouts.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/sequence.hpp"
#include "support/cli_runner.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::io {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

constexpr std::int64_t kT0 = 1'504'645'177'500'000;

EventChunk events(std::size_t n, std::int64_t t0, std::int64_t step_us, SensorSize s, int positive_every = 2) {
  EventChunk e;
  for (std::size_t i = 0; i < n; ++i) {
    e.push_back({t0 + static_cast<std::int64_t>(i) * step_us, static_cast<std::uint16_t>((7 * i) % s.width_px),
                 static_cast<std::uint16_t>((3 * i) % s.height_px),
                 static_cast<std::int8_t>(i % static_cast<std::size_t>(positive_every) == 0 ? 1 : -1)});
  }
  return e;
}

// indoor_flying-like MVSEC folder: 3 s of events (left 3000, right 2000), gt, real camchain and maps.
void make_mvsec_dir(const fs::path& d, bool with_maps = true) {
  fs::create_directories(d);
  test::h5::write_mvsec_data(d / "seq1_data.hdf5", test::h5::mvsec_rows(events(3000, kT0, 1000, {346, 260})),
                             test::h5::mvsec_rows(events(2000, kT0 + 500, 1500, {346, 260}, 4)));
  std::vector<double> t;
  std::vector<Mat4> poses;
  for (int i = 0; i < 31; ++i) {
    t.push_back(static_cast<double>(kT0) / 1e6 + 0.25 + 0.1 * i);
    Mat4 T = Mat4::Identity();
    T(0, 3) = 0.1 * i;  // 3 m in total
    poses.push_back(T);
  }
  test::h5::write_mvsec_gt(d / "seq1_gt.hdf5", t, poses);
  const fs::path real = test::data_path("mvsec_indoor_flying1");
  fs::copy_file(real / "camchain-imucam-indoor_flying.yaml", d / "camchain-imucam-indoor_flying.yaml");
  if (with_maps) {
    for (const char* m : {"left_x", "left_y", "right_x", "right_y"}) {
      fs::copy_file(real / fmt::format("indoor_flying_{}_map.txt", m), d / fmt::format("indoor_flying_{}_map.txt", m));
    }
  }
}

void make_dsec_dir(const fs::path& d) {
  fs::create_directories(d / "events/left");
  fs::create_directories(d / "events/right");
  fs::create_directories(d / "calibration");
  test::h5::DsecLayout layout;
  layout.t_offset_us = 36'470'000'000;
  layout.chunk_rows = 512;
  test::h5::write_dsec_events(d / "events/left/events.h5", events(4000, 36'470'000'100, 500, {640, 480}), layout);
  test::h5::write_dsec_events(d / "events/right/events.h5", events(3000, 36'470'000'300, 700, {640, 480}), layout);
  fs::copy_file(test::data_path("dsec_zurich_city_04/calib_zurich_city_04_a/cam_to_cam.yaml"),
                d / "calibration/cam_to_cam.yaml");
  write_file_atomic(d / "groundtruth.tum", "36470.500000 0 0 0 0 0 0 1\n36471.500000 10 0 0 0 0 0 1\n");
}

class Sequence : public ::testing::Test {
 protected:
  test::TempDir tmp_{"esvo_io_seq"};
};

TEST_F(Sequence, MvsecDiscoveryAndMaps) {
  const fs::path d = tmp_ / "if1";
  make_mvsec_dir(d);
  InputConfig cfg;
  cfg.path = d.string();
  cfg.rectification = RectificationSource::Maps;
  OpenedSequence s = open_sequence(cfg);
  EXPECT_EQ(s.kind, DatasetKind::Mvsec);
  EXPECT_EQ(s.name, "seq1");
  EXPECT_EQ(s.calibration_path.filename(), "camchain-imucam-indoor_flying.yaml");
  EXPECT_EQ(s.reference_path.filename(), "seq1_gt.hdf5");
  ASSERT_TRUE(s.left_map.has_value());
  ASSERT_TRUE(s.right_map.has_value());
  EXPECT_NEAR(s.left_map->raw_to_rect_x(0, 0), -106.6652, 1e-4);
  EXPECT_EQ(s.window, (TimeWindow{kT0, kT0 + 2999 * 1000 + 1}));
  EXPECT_EQ(s.source->info().num_left, 3000U);
  EXPECT_EQ(s.source->info().num_right, 2000U);
  EXPECT_NEAR(s.rig.baseline_m, 0.0998821, 1e-6);
  // The data file itself works too.
  cfg.path = (d / "seq1_data.hdf5").string();
  cfg.rectification = RectificationSource::Calibration;
  OpenedSequence f = open_sequence(cfg);
  EXPECT_EQ(f.kind, DatasetKind::Mvsec);
  EXPECT_FALSE(f.left_map.has_value());
}

TEST_F(Sequence, GroundtruthTumIsPreferredAndExplicitPathsOverride) {
  const fs::path d = tmp_ / "if1";
  make_mvsec_dir(d, false);
  write_file_atomic(d / "groundtruth.tum", "1504645177.6 0 0 0 0 0 0 1\n");
  InputConfig cfg;
  cfg.path = d.string();
  EXPECT_EQ(discover_sequence(cfg).reference.filename(), "groundtruth.tum");
  cfg.reference = (d / "seq1_gt.hdf5").string();
  EXPECT_EQ(discover_sequence(cfg).reference.filename(), "seq1_gt.hdf5");
  fs::copy_file(d / "camchain-imucam-indoor_flying.yaml", tmp_ / "my_calib.yaml");
  cfg.calibration = (tmp_ / "my_calib.yaml").string();
  EXPECT_EQ(discover_sequence(cfg).calibration, tmp_ / "my_calib.yaml");
  cfg.reference = (d / "missing.tum").string();
  EXPECT_THROW((void)discover_sequence(cfg), IoError);
}

TEST_F(Sequence, AmbiguousAndMissingFilesNameDirAndPattern) {
  const fs::path d = tmp_ / "if1";
  make_mvsec_dir(d, false);
  InputConfig cfg;
  cfg.path = d.string();
  fs::copy_file(d / "seq1_data.hdf5", d / "seq2_data.hdf5");
  try {
    (void)discover_sequence(cfg);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(d.string()), HasSubstr("ambiguous"), HasSubstr("*_data.hdf5"),
                                HasSubstr("seq1_data.hdf5, seq2_data.hdf5")));
  }
  fs::remove(d / "seq2_data.hdf5");
  fs::remove(d / "camchain-imucam-indoor_flying.yaml");
  try {
    (void)discover_sequence(cfg);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(d.string()), HasSubstr("camchain-imucam-*.yaml")));
  }
  fs::create_directories(tmp_ / "empty");
  cfg.path = (tmp_ / "empty").string();
  EXPECT_THROW((void)discover_sequence(cfg), IoError);
  cfg.dataset = DatasetKind::Dsec;
  try {
    (void)discover_sequence(cfg);
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("events/left/events.h5"));
  }
}

TEST_F(Sequence, DsecDiscoveryAndSelection) {
  const fs::path d = tmp_ / "zurich_city_04_a";
  make_dsec_dir(d);
  InputConfig cfg;
  cfg.path = d.string();
  OpenedSequence s = open_sequence(cfg);
  EXPECT_EQ(s.kind, DatasetKind::Dsec);
  EXPECT_EQ(s.name, "zurich_city_04_a");
  EXPECT_EQ(s.reference_path.filename(), "groundtruth.tum");
  EXPECT_NEAR(s.rig.baseline_m, 0.599, 0.0005);
  EXPECT_EQ(s.window.begin_us, 36'470'000'100);
  EXPECT_EQ(s.source->info().num_left, 4000U);

  // first_event: [0.5 s, 0.5 s + 1 s) after the first event.
  cfg.window = {WindowOrigin::FirstEvent, 0.5, 1.0};
  s = open_sequence(cfg);
  EXPECT_EQ(s.window, (TimeWindow{36'470'500'100, 36'471'500'100}));
  EXPECT_EQ(s.source->info().num_left, 2000U);  // one event every 500 µs
  // first_pose: the reference starts at 36470.5 s.
  cfg.window = {WindowOrigin::FirstPose, 0.25, 0.5};
  s = open_sequence(cfg);
  EXPECT_EQ(s.window, (TimeWindow{36'470'750'000, 36'471'250'000}));
  // absolute, open-ended.
  cfg.window = {WindowOrigin::Absolute, 36471.0, 0.0};
  s = open_sequence(cfg);
  EXPECT_EQ(s.window.begin_us, 36'471'000'000);
  EXPECT_EQ(s.window.end_us, 36'470'000'300 + 2999 * 700 + 1);  // the right camera's last event
  // Empty selection.
  cfg.window = {WindowOrigin::FirstEvent, 100.0, 1.0};
  try {
    (void)open_sequence(cfg);
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr(d.string()), HasSubstr("empty or outside")));
  }
  // first_pose without a reference.
  fs::remove(d / "groundtruth.tum");
  cfg.window = {WindowOrigin::FirstPose, 0.0, 0.0};
  EXPECT_THROW((void)open_sequence(cfg), DataError);
}

TEST_F(Sequence, TextInputIsAConfigError) {
  InputConfig cfg;
  cfg.dataset = DatasetKind::Text;
  cfg.path = tmp_.path().string();
  EXPECT_THROW((void)discover_sequence(cfg), ConfigError);
}

TEST_F(Sequence, InfoReportsExactCountsForMvsecAndDsec) {
  make_mvsec_dir(tmp_ / "mvsec");
  make_dsec_dir(tmp_ / "dsec");
  const auto r = test::run_cli({"info", (tmp_ / "mvsec").string(), (tmp_ / "dsec").string(), "--json"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j.size(), 2U);
  EXPECT_EQ(j[0]["events"]["left"], 3000);
  EXPECT_EQ(j[0]["events"]["right"], 2000);
  EXPECT_EQ(j[0]["sensor"]["width_px"], 346);
  EXPECT_EQ(j[0]["dataset"], "mvsec");
  EXPECT_EQ(j[0]["span"]["begin_s"], "1504645177.500000");
  EXPECT_DOUBLE_EQ(j[0]["positive_fraction"]["left"].get<double>(), 0.5);
  EXPECT_DOUBLE_EQ(j[0]["positive_fraction"]["right"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(j[0]["event_rate_per_s"]["left"]["median"].get<double>(), 1000.0);
  EXPECT_EQ(j[0]["calibration"]["distortion"], "equidistant");
  EXPECT_NEAR(j[0]["calibration"]["focal_baseline_px_m"].get<double>(), 19.9418, 1e-4);
  EXPECT_EQ(j[0]["reference"]["poses"], 31);
  EXPECT_NEAR(j[0]["reference"]["path_length_m"].get<double>(), 3.0, 1e-9);
  EXPECT_EQ(j[1]["events"]["left"], 4000);
  EXPECT_EQ(j[1]["events"]["right"], 3000);
  EXPECT_EQ(j[1]["sensor"]["width_px"], 640);
  EXPECT_EQ(j[1]["calibration"]["distortion"], "radtan");
  EXPECT_NEAR(j[1]["reference"]["path_length_m"].get<double>(), 10.0, 1e-9);
  // Text output names the same numbers.
  const auto t = test::run_cli({"info", (tmp_ / "dsec").string()});
  ASSERT_EQ(t.exit_code, 0) << t.err;
  EXPECT_THAT(t.out, AllOf(HasSubstr("left 4000, right 3000"), HasSubstr("640 x 480"), HasSubstr("radtan")));
}

TEST_F(Sequence, InfoExitsThreeOnBadInput) {
  make_mvsec_dir(tmp_ / "m", false);
  fs::remove(tmp_ / "m" / "seq1_gt.hdf5");
  {
    test::h5::Writer w(tmp_ / "m" / "seq1_data.hdf5");  // re-created without the right camera
    w.write_f64("/davis/left/events", {1, 4}, {0, 0, 1, 1});
  }
  const auto r = test::run_cli({"info", (tmp_ / "m").string()});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_THAT(r.err, AllOf(HasSubstr("seq1_data.hdf5"), HasSubstr("/davis/right/events")));
  const auto r2 = test::run_cli({"info", (tmp_ / "nothing").string()});
  EXPECT_EQ(r2.exit_code, 3);
  EXPECT_THAT(r2.err, HasSubstr("nothing"));
}

}  // namespace
}  // namespace esvo::io
