// tools/fetch_dataset against a local file:// mirror built in a temp dir: download, verify, unpack
// into the discovery layout (checked with esvo-cli info), resume/skip, checksum failure.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "esvo/io/atomic_file.hpp"
#include "support/cli_runner.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::io {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
namespace fs = std::filesystem;

const fs::path kTool = fs::path(ESVO_SOURCE_DIR) / "tools/fetch_dataset";

std::string quote(const fs::path& p) {
  std::string q(1, '\'');
  q += p.string();
  q += '\'';
  return q;
}

// Runs a shell command; returns the exit code, output in *out.
int sh(const std::string& cmd, const fs::path& log, std::string* out) {
  const int status = std::system((cmd + " >" + quote(log) + " 2>&1").c_str());
  *out = test::slurp(log);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

bool have_tools() {
  return std::system("command -v curl >/dev/null && command -v unzip >/dev/null && command -v python3 >/dev/null") == 0;
}

// Zips `files` (paths relative to `dir`) into `zip`.
void make_zip(const fs::path& zip, const fs::path& dir, const std::vector<std::string>& files) {
  fs::create_directories(zip.parent_path());
  std::string cmd = "cd " + quote(dir) +
                    " && { [ -x /usr/bin/python3 ] && P=/usr/bin/python3 || P=python3; } && $P -m zipfile -c " +
                    quote(zip);
  for (const auto& f : files) cmd += " '" + f + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
}

EventChunk few_events(std::int64_t t0, std::size_t n) {
  EventChunk e;
  for (std::size_t i = 0; i < n; ++i) {
    e.push_back({t0 + 100 * static_cast<std::int64_t>(i), static_cast<std::uint16_t>(i % 640),
                 static_cast<std::uint16_t>(i % 480), 1});
  }
  return e;
}

TEST(FetchDataset, DsecSequenceFromAFileMirror) {
  if (!have_tools()) GTEST_SKIP() << "curl, unzip or python3 missing";
  test::TempDir tmp("esvo_io_fetch");
  const fs::path mirror = tmp / "mirror";
  const fs::path stage = tmp / "stage";
  const std::string seq = "zurich_city_04_a";
  // The zips as DSEC ships them (events.h5 + rectify_map.h5; the calibration under calibration/).
  for (const char* side : {"left", "right"}) {
    fs::create_directories(stage / side);
    test::h5::DsecLayout layout;
    layout.t_offset_us = 36'470'000'000;
    test::h5::write_dsec_events(stage / side / "events.h5", few_events(36'470'001'000, side[0] == 'l' ? 700 : 600),
                                layout);
    std::vector<float> mx(4 * 3), my(4 * 3);  // content irrelevant here: only the layout is checked
    test::h5::write_dsec_rectify_map(stage / side / "rectify_map.h5", {4, 3}, mx, my);
    make_zip(mirror / "train" / seq / (seq + "_events_" + side + ".zip"), stage / side,
             {"events.h5", "rectify_map.h5"});
  }
  fs::create_directories(stage / "calib/calibration");
  fs::copy_file(test::data_path("dsec_zurich_city_04/calib_zurich_city_04_a/cam_to_cam.yaml"),
                stage / "calib/calibration/cam_to_cam.yaml");
  fs::copy_file(test::data_path("dsec_zurich_city_04/calib_zurich_city_04_a/cam_to_lidar.yaml"),
                stage / "calib/calibration/cam_to_lidar.yaml");
  make_zip(mirror / "train" / seq / (seq + "_calibration.zip"), stage / "calib",
           {"calibration/cam_to_cam.yaml", "calibration/cam_to_lidar.yaml"});
  // The optional reference (its sha256 is in the manifest).
  fs::create_directories(mirror / "extra");
  fs::copy_file(test::data_path("dsec_zurich_city_04/zurich_city_04_stamped_groundtruth_esptam.txt"),
                mirror / "extra/stamped_groundtruth.txt");

  const fs::path data = tmp / "data";
  const std::string cmd =
      quote(kTool) + " --dest " + quote(data) + " --mirror file://" + mirror.string() + " --with-reference " + seq;
  std::string out;
  ASSERT_EQ(sh(cmd, tmp / "log1", &out), 0) << out;
  EXPECT_TRUE(fs::is_regular_file(data / seq / "events/left/events.h5"));
  EXPECT_TRUE(fs::is_regular_file(data / seq / "events/right/rectify_map.h5"));
  EXPECT_TRUE(fs::is_regular_file(data / seq / "calibration/cam_to_cam.yaml"));
  EXPECT_TRUE(fs::is_regular_file(data / seq / "groundtruth.tum"));

  // The result is what discovery expects.
  const auto info = test::run_cli({"info", (data / seq).string(), "--json"});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  const auto j = nlohmann::json::parse(info.out);
  EXPECT_EQ(j[0]["events"]["left"], 700);
  EXPECT_EQ(j[0]["events"]["right"], 600);
  EXPECT_EQ(j[0]["reference"]["poses"], 6205);

  // A second run downloads nothing.
  ASSERT_EQ(sh(cmd, tmp / "log2", &out), 0) << out;
  EXPECT_THAT(out, HasSubstr("have zurich_city_04_a_events_left.zip"));
  EXPECT_THAT(out, ::testing::Not(HasSubstr("get ")));

  // A corrupted reference in the mirror fails the checksum: exit 3, file removed.
  fs::remove(data / seq / "groundtruth.tum");
  write_file_atomic(mirror / "extra/stamped_groundtruth.txt", "1 0 0 0 0 0 0 1\n");
  EXPECT_EQ(sh(cmd, tmp / "log3", &out), 3) << out;
  EXPECT_THAT(out, HasSubstr("verification failed"));
  EXPECT_FALSE(fs::exists(data / seq / "groundtruth.tum"));
}

TEST(FetchDataset, UsageErrorsAndMissingFiles) {
  if (!have_tools()) GTEST_SKIP() << "curl, unzip or python3 missing";
  test::TempDir tmp("esvo_io_fetch2");
  std::string out;
  EXPECT_EQ(sh(quote(kTool) + " --dest " + quote(tmp / "d") + " no_such_sequence", tmp / "l1", &out), 2) << out;
  EXPECT_THAT(out, HasSubstr("unknown sequence"));
  EXPECT_EQ(sh(quote(kTool), tmp / "l2", &out), 2) << out;
  ASSERT_EQ(sh(quote(kTool) + " --list all", tmp / "l3", &out), 0) << out;
  EXPECT_THAT(out, AllOf(HasSubstr("indoor_flying4"), HasSubstr("zurich_city_11_a_events_right.zip")));
  // Nothing in the mirror: exit 3 naming the URL.
  fs::create_directories(tmp / "empty");
  EXPECT_EQ(sh(quote(kTool) + " --dest " + quote(tmp / "d") + " --mirror file://" + (tmp / "empty").string() +
                   " indoor_flying1",
               tmp / "l4", &out),
            3)
      << out;
  EXPECT_THAT(out, AllOf(HasSubstr("download failed"), HasSubstr("indoor_flying/indoor_flying1_data.hdf5")));
}

}  // namespace
}  // namespace esvo::io
