// io: byte-exact TUM write/read round trip, exact ns timestamps, malformed lines, atomic writes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/trajectory_io.hpp"
#include "support/temp_dir.hpp"

namespace esvo::io {
namespace {
namespace fs = std::filesystem;
using ::testing::HasSubstr;

std::vector<SE3> some_poses() {
  std::vector<SE3> poses;
  for (int i = 0; i < 5; ++i) {
    poses.emplace_back(SO3::exp(Vec3(0.1 * i, -0.2, 0.3 + i)), Vec3(1.0 * i, -2.5, 1e-3 * i));
  }
  return poses;
}

TEST(Tum, WriteReadWriteIsByteExact) {
  test::TempDir dir;
  const std::vector<std::int64_t> t_us{1504645177500000, 1504645177510001, 1504645177520999, 1504645177530000,
                                       1504645177999999};
  write_tum(dir / "a.tum", t_us, some_poses(), {"frame: T_world_cam", "time: seconds"});
  const Trajectory back = read_tum(dir / "a.tum");
  ASSERT_EQ(back.size(), 5U);
  for (std::size_t i = 0; i < t_us.size(); ++i) EXPECT_EQ(back.t_ns[i], t_us[i] * 1000);
  std::vector<std::int64_t> t2;
  for (auto ns : back.t_ns) t2.push_back(ns / 1000);
  write_tum(dir / "b.tum", t2, back.poses, {"frame: T_world_cam", "time: seconds"});
  EXPECT_EQ(test::slurp(dir / "a.tum"), test::slurp(dir / "b.tum"));
  EXPECT_THAT(test::slurp(dir / "a.tum"), HasSubstr("# frame: T_world_cam\n"));
}

TEST(Tum, QuaternionIsCanonical) {
  const SE3 T(SO3(Eigen::Quaterniond(-0.5, 0.5, 0.5, 0.5)), Vec3::Zero());
  EXPECT_EQ(format_tum_line(1, T),
            "0.000001 0.000000000 0.000000000 0.000000000 -0.500000000 -0.500000000 "
            "-0.500000000 0.500000000");
}

TEST(Tum, ReadsForeignFilesExactly) {
  const Trajectory t = parse_tum("# comment\n36470.775123456 1 2 3 0 0 0 1\n\n1.5 1 2 3 0 0 0.7071 0.7071\n", "x");
  ASSERT_EQ(t.size(), 2U);
  EXPECT_EQ(t.t_ns[0], 36470775123456);
  EXPECT_EQ(t.t_ns[1], 1500000000);
  EXPECT_NEAR(t.poses[1].so3().angle(), M_PI / 2, 1e-4);
}

TEST(Tum, MalformedLinesNameFileAndLine) {
  try {
    (void)parse_tum("1 2 3\n", "ref.tum");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("ref.tum:1"));
    EXPECT_THAT(e.what(), HasSubstr("8 columns"));
  }
  EXPECT_THROW((void)parse_tum("1 2 3 4 0 0 0 0\n", "z"), DataError);
  EXPECT_THROW((void)parse_tum("1 2 3 4 0 0 nan 1\n", "z"), DataError);
  EXPECT_THROW((void)parse_tum("x 2 3 4 0 0 0 1\n", "z"), DataError);
  EXPECT_THROW((void)read_tum("/nonexistent/file.tum"), IoError);
}

TEST(AtomicFile, NoPartialFileAfterFailure) {
  test::TempDir dir;
  const fs::path target = dir / "out.json";
  write_file_atomic(target, "old");
  try {
    AtomicFile f(target);
    f.stream() << "half-written new content";
    throw std::runtime_error("simulated failure before commit");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(test::slurp(target), "old");
  // Only the target remains: the temporary is gone.
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1U);
}

TEST(AtomicFile, CommitReplaces) {
  test::TempDir dir;
  AtomicFile f(dir / "x.txt");
  f.stream() << "new";
  EXPECT_FALSE(fs::exists(dir / "x.txt"));
  f.commit();
  EXPECT_EQ(test::slurp(dir / "x.txt"), "new");
}

TEST(AtomicFile, UnwritableDirectoryIsAnIoError) {
  EXPECT_THROW(write_file_atomic("/nonexistent_dir/x.txt", "a"), IoError);
}

}  // namespace
}  // namespace esvo::io
