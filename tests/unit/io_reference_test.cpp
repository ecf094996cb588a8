// Reference trajectories (MVSEC gt.hdf5, TUM) and the T_ref_cam extrinsic.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/reference.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::io {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::vector<Mat4> some_poses(std::size_t n) {
  std::vector<Mat4> out;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = 0.01 * static_cast<double>(i);
    Vec6 xi;
    xi << 0.1 * a, -0.2 * a, 0.3 * a, 0.5 * a, -0.3 * a, 0.2 * a;
    out.push_back(SE3::exp(xi).matrix());
  }
  return out;
}

TEST(MvsecGt, PosesAndMicrosecondStamps) {
  test::TempDir dir("esvo_io_gt");
  const std::vector<double> t{1504645177.5002, 1504645177.5121, 1504645177.52431};
  const auto poses = some_poses(3);
  test::h5::write_mvsec_gt(dir / "s_gt.hdf5", t, poses);
  const Trajectory tr = load_mvsec_gt(dir / "s_gt.hdf5");
  ASSERT_EQ(tr.size(), 3U);
  EXPECT_EQ(tr.t_ns, (std::vector<std::int64_t>{1504645177500200000, 1504645177512100000, 1504645177524310000}));
  for (std::size_t i = 0; i < 3; ++i) EXPECT_LT((tr.poses[i].matrix() - poses[i]).cwiseAbs().maxCoeff(), 1e-12);
  // load_reference dispatches on content.
  EXPECT_EQ(load_reference(dir / "s_gt.hdf5").t_ns, tr.t_ns);
}

TEST(MvsecGt, SkipsNonFinitePosesRejectsBadOnes) {
  test::TempDir dir("esvo_io_gt2");
  auto poses = some_poses(4);
  poses[1](0, 3) = std::numeric_limits<double>::quiet_NaN();
  test::h5::write_mvsec_gt(dir / "a_gt.hdf5", {1.0, 2.0, 3.0, 4.0}, poses);
  EXPECT_EQ(load_mvsec_gt(dir / "a_gt.hdf5").size(), 3U);
  poses = some_poses(4);
  poses[2](0, 0) = 2.0;
  test::h5::write_mvsec_gt(dir / "b_gt.hdf5", {1.0, 2.0, 3.0, 4.0}, poses);
  try {
    (void)load_mvsec_gt(dir / "b_gt.hdf5");
    FAIL();
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("b_gt.hdf5"), HasSubstr("/davis/left/pose row 2"), HasSubstr("rotation")));
  }
  test::h5::write_mvsec_gt(dir / "c_gt.hdf5", {1.0, 3.0, 2.0, 4.0}, some_poses(4));
  EXPECT_THROW((void)load_mvsec_gt(dir / "c_gt.hdf5"), DataError);
  test::h5::write_mvsec_gt(dir / "d_gt.hdf5", {1.0, 2.0}, some_poses(3));
  try {
    (void)load_mvsec_gt(dir / "d_gt.hdf5");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("d_gt.hdf5"), HasSubstr("/davis/left/pose_ts")));
  }
  {
    test::h5::Writer w(dir / "e_gt.hdf5");
    w.write_f64("/davis/left/pose_ts", {1}, {1.0});
  }
  try {
    (void)load_mvsec_gt(dir / "e_gt.hdf5");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("e_gt.hdf5"), HasSubstr("/davis/left/pose not found")));
  }
}

TEST(Reference, TumTextAndMissingFile) {
  test::TempDir dir("esvo_io_ref");
  write_file_atomic(dir / "groundtruth.tum", "# t tx ty tz qx qy qz qw\n10.5 0 0 0 0 0 0 1\n11.5 3 4 0 0 0 0 1\n");
  const Trajectory t = load_reference(dir / "groundtruth.tum");
  EXPECT_EQ(t.t_ns, (std::vector<std::int64_t>{10'500'000'000, 11'500'000'000}));
  EXPECT_DOUBLE_EQ(path_length_m(t), 5.0);
  EXPECT_THROW((void)load_reference(dir / "missing.tum"), IoError);
  write_file_atomic(dir / "empty.tum", "# nothing\n");
  EXPECT_THROW((void)load_reference(dir / "empty.tum"), DataError);
}

TEST(RefExtrinsic, IdentityFileAndCalibration) {
  test::TempDir dir("esvo_io_ext");
  EXPECT_LT((load_ref_extrinsic("", "").matrix() - Mat4::Identity()).norm(), 1e-15);
  write_file_atomic(dir / "T.txt", "# T_ref_cam\n0 -1 0 0.5  # rotation about z\n1 0 0 -0.25\n0 0 1 2\n0 0 0 1\n");
  const SE3 T = load_ref_extrinsic((dir / "T.txt").string(), "");
  EXPECT_NEAR(T.translation().x(), 0.5, 1e-15);
  EXPECT_NEAR(T.translation().z(), 2.0, 1e-15);
  EXPECT_NEAR((T.so3() * Vec3(1, 0, 0)).y(), 1.0, 1e-12);
  const auto calib = test::data_path("dsec_zurich_city_04/calib_zurich_city_04_a/cam_to_cam.yaml");
  const SE3 T10 = load_ref_extrinsic("calib:T_10", calib);
  EXPECT_NEAR(T10.translation().x(), -0.043722240320426424, 1e-15);
  EXPECT_THROW((void)load_ref_extrinsic("calib:T_10", ""), IoError);
  EXPECT_THROW((void)load_ref_extrinsic("calib:T_99", calib), IoError);
  write_file_atomic(dir / "short.txt", "1 0 0 0\n0 1 0 0\n0 0 1 0\n");
  try {
    (void)load_ref_extrinsic((dir / "short.txt").string(), "");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("short.txt"), HasSubstr("found 12 numbers, expected 16")));
  }
  write_file_atomic(dir / "skew.txt", "1 0.5 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n");
  EXPECT_THROW((void)load_ref_extrinsic((dir / "skew.txt").string(), ""), DataError);
  EXPECT_THROW((void)load_ref_extrinsic((dir / "nope.txt").string(), ""), IoError);
}

}  // namespace
}  // namespace esvo::io
