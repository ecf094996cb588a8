// Calibration readers against the real MVSEC camchain + official maps and the real DSEC
// zurich_city_04 cam_to_cam.yaml in tests/data/; and their error messages.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/calibration.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::io {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// The official MVSEC indoor_flying calibration and rectification maps, and DSEC zurich_city_04's.
std::filesystem::path mvsec_dir() { return test::data_path("mvsec_indoor_flying1"); }
std::filesystem::path camchain() { return mvsec_dir() / "camchain-imucam-indoor_flying.yaml"; }
std::filesystem::path dsec_calib() {
  return test::data_path("dsec_zurich_city_04/calib_zurich_city_04_a/cam_to_cam.yaml");
}

TEST(MvsecCamchain, RigFromTheRealCamchain) {
  const StereoRig rig = load_mvsec_camchain(camchain());
  EXPECT_EQ(rig.left.size(), (SensorSize{346, 260}));
  EXPECT_EQ(rig.left.distortion(), DistortionModel::Equidistant);
  EXPECT_DOUBLE_EQ(rig.left.intrinsics().fx, 226.38018519795807);
  EXPECT_DOUBLE_EQ(rig.right.coeffs()[3], 0.005194706897326005);
  EXPECT_DOUBLE_EQ(rig.K_rect.fx, 199.6530123165822);
  EXPECT_DOUBLE_EQ(rig.K_rect.cy, 126.81215684365904);
  EXPECT_NEAR(rig.baseline_m, 19.941771812941038 / 199.6530123165822, 1e-15);
  EXPECT_NEAR(rig.T_right_left.translation().x(), -0.09988137641750752, 1e-15);
  EXPECT_LT(rig.rectification_error(), 1e-5);
  // The rectified right camera sits at +baseline along x of the rectified left frame.
  const Vec3 t_rect = rig.R_rect_right * rig.T_right_left.translation();
  EXPECT_NEAR(t_rect.x(), -rig.baseline_m, 1e-6);
  EXPECT_NEAR(t_rect.y(), 0.0, 1e-6);
  EXPECT_NEAR(t_rect.z(), 0.0, 1e-6);
}

// The rectification computed from the camchain reproduces the official forward maps.
TEST(MvsecCamchain, ReproducesTheOfficialRectificationMaps) {
  const StereoRig rig = load_mvsec_camchain(camchain());
  for (const char* side : {"left", "right"}) {
    const bool left = std::string(side) == "left";
    const std::filesystem::path dir = mvsec_dir();
    const ForwardMap map = load_mvsec_map(dir / fmt::format("indoor_flying_{}_x_map.txt", side),
                                          dir / fmt::format("indoor_flying_{}_y_map.txt", side), rig.left.size());
    const RectificationLut lut(left ? rig.left : rig.right, left ? rig.R_rect_left : rig.R_rect_right, rig.K_rect,
                               rig.rect_size);
    double max_err = 0.0;
    std::size_t compared = 0;
    for (int y = 0; y < 260; ++y) {
      for (int x = 0; x < 346; ++x) {
        const float mx = map.x[static_cast<std::size_t>(y * 346 + x)];
        const float my = map.y[static_cast<std::size_t>(y * 346 + x)];
        if (!(mx >= 0 && mx <= 345 && my >= 0 && my <= 259)) continue;
        ++compared;
        max_err = std::max({max_err, std::abs(lut.raw_to_rect_x(x, y) - static_cast<double>(mx)),
                            std::abs(lut.raw_to_rect_y(x, y) - static_cast<double>(my))});
      }
    }
    std::cout << "[info] " << side << ": max |computed - official| = " << max_err << " px over " << compared
              << " pixels\n";
    EXPECT_GT(compared, 346U * 260U / 2) << side;
    EXPECT_LT(max_err, 0.01) << side << " camera: max |computed - official| = " << max_err << " px";
  }
}

TEST(MvsecCamchain, OfficialMapsBecomeTheLutForwardTable) {
  const StereoRig rig = load_mvsec_camchain(camchain());
  ForwardMap map = load_mvsec_map(mvsec_dir() / "indoor_flying_left_x_map.txt",
                                  mvsec_dir() / "indoor_flying_left_y_map.txt", rig.left.size());
  const float x00 = map.x[0];
  const float y_last = map.y.back();
  const RectificationLut lut = make_lut(rig, CameraId::Left, std::move(map));
  EXPECT_FLOAT_EQ(lut.raw_to_rect_x(0, 0), x00);
  EXPECT_NEAR(x00, -106.6652, 1e-4);  // the official map's first entry
  EXPECT_FLOAT_EQ(lut.raw_to_rect_y(345, 259), y_last);
  EXPECT_NEAR(y_last, 312.2727, 1e-4);
}

TEST(DsecCamToCam, RigFromTheRealZurichCity04Calibration) {
  const DsecCalibration c = load_dsec_cam_to_cam(dsec_calib());
  const StereoRig& rig = c.rig;
  EXPECT_EQ(rig.left.size(), (SensorSize{640, 480}));
  EXPECT_EQ(rig.left.distortion(), DistortionModel::RadTan);
  EXPECT_DOUBLE_EQ(rig.left.intrinsics().fx, 553.4686750102932);
  EXPECT_DOUBLE_EQ(rig.right.intrinsics().cx, 336.87432177064744);
  EXPECT_DOUBLE_EQ(rig.K_rect.fx, 569.2873535700672);
  EXPECT_EQ(rig.rect_size, (SensorSize{640, 480}));
  // R_rect3 · R_30 · R_rect0ᵀ = I and the rectified baseline 0.599 m (= 1 / Q[3,2] of cams_03).
  const Mat3 E = rig.R_rect_right.matrix() * rig.T_right_left.rotation_matrix() * rig.R_rect_left.matrix().transpose();
  EXPECT_LT((E - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(rig.baseline_m, 0.599, 0.0005);
  EXPECT_NEAR(rig.baseline_m, 1.0 / 1.6693566743882104, 1e-5);
  EXPECT_NEAR(rig.T_right_left.translation().x(), -0.599011, 1e-6);  // T_32 T_21 T_10: left to right event camera
  EXPECT_NEAR(rig.T_right_left.rotation_matrix()(2, 0), -0.018715, 1e-6);
  EXPECT_NEAR(c.T_10.translation().x(), -0.043722240320426424, 1e-15);
  EXPECT_NEAR(c.T_10.rotation_matrix()(0, 2), 0.020857245142004693, 1e-9);
}

TEST(StereoCalibration, DetectsTheFormat) {
  EXPECT_DOUBLE_EQ(load_stereo_calibration(camchain()).K_rect.fx, 199.6530123165822);
  EXPECT_DOUBLE_EQ(load_stereo_calibration(dsec_calib()).K_rect.fx, 569.2873535700672);
}

// Writes `text` with `from` replaced by `to` and expects an IoError mentioning every `needles`.
void expect_broken(const std::filesystem::path& original, const std::string& from, const std::string& to,
                   const std::vector<std::string>& needles) {
  test::TempDir dir("esvo_io_calib");
  std::string text = read_file(original);
  const auto pos = text.find(from);
  ASSERT_NE(pos, std::string::npos) << from;
  text.replace(pos, from.size(), to);
  const auto path = dir / original.filename().string();
  write_file_atomic(path, text);
  try {
    (void)load_stereo_calibration(path);
    FAIL() << "expected an IoError after replacing " << from;
  } catch (const IoError& e) {
    const std::string msg = e.what();
    EXPECT_THAT(msg, HasSubstr(path.string()));
    for (const auto& n : needles) EXPECT_THAT(msg, HasSubstr(n));
    EXPECT_EQ(msg.find('\n'), std::string::npos) << "one-line message: " << msg;
  }
}

TEST(CalibrationErrors, NameTheFileAndTheKey) {
  expect_broken(camchain(), "  T_cn_cnm1:", "  T_cn_cnm1_renamed:", {"cam1.T_cn_cnm1", "missing"});
  expect_broken(camchain(), "- [0.9999285439274112, 0.011088072985503046", "- [0.5, 0.011088072985503046",
                {"cam1.T_cn_cnm1", "not a rotation"});
  expect_broken(camchain(), "  - [-0.014996983873604017, 0.9998748347535599, 0.005040367172759556]\n", "",
                {"cam0.rectification_matrix", "3x3"});
  expect_broken(camchain(), "distortion_model: equidistant", "distortion_model: kannala",
                {"cam0.distortion_model", "kannala"});
  expect_broken(camchain(), "resolution: [346, 260]", "resolution: [346]", {"cam0.resolution"});
  expect_broken(camchain(), "intrinsics: [226.38018519795807", "intrinsics: [abc", {"cam0.intrinsics", "number"});
  expect_broken(dsec_calib(), "  R_rect3:", "  R_rect3_x:", {"extrinsics.R_rect3", "missing"});
  expect_broken(dsec_calib(), "  T_32:\n  - - 0.9999876185667624", "  T_32:\n  - - 0.3",
                {"extrinsics.T_32", "rotation"});
  expect_broken(dsec_calib(), "camRect0:", "camRectZero:", {"intrinsics.camRect0", "missing"});
}

TEST(CalibrationErrors, MissingAndInvalidFiles) {
  test::TempDir dir("esvo_io_calib2");
  EXPECT_THROW((void)load_stereo_calibration(dir / "none.yaml"), IoError);
  write_file_atomic(dir / "bad.yaml", "cam0: [unclosed\n");
  try {
    (void)load_stereo_calibration(dir / "bad.yaml");
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("bad.yaml"), HasSubstr("YAML")));
  }
  write_file_atomic(dir / "other.yaml", "foo: 1\n");
  EXPECT_THROW((void)load_stereo_calibration(dir / "other.yaml"), IoError);
}

TEST(RectificationMaps, TextMapWithTheWrongShapeNamesFileAndLine) {
  test::TempDir dir("esvo_io_map");
  write_file_atomic(dir / "x.txt", "1 2 3\n4 5 6\n");
  write_file_atomic(dir / "y.txt", "1 2 3\n4 5\n");
  write_file_atomic(dir / "z.txt", "1 2 3\n");
  EXPECT_EQ(load_mvsec_map(dir / "x.txt", dir / "x.txt", {3, 2}).x, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  try {
    (void)load_mvsec_map(dir / "x.txt", dir / "y.txt", {3, 2});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("y.txt:2"), HasSubstr("expected 3 values")));
  }
  EXPECT_THROW((void)load_mvsec_map(dir / "z.txt", dir / "z.txt", {3, 2}), IoError);
}

TEST(RectificationMaps, DsecRectifyMapH5) {
  test::TempDir dir("esvo_io_rmap");
  const SensorSize s{4, 3};
  std::vector<float> mx(12), my(12);
  for (int i = 0; i < 12; ++i) {
    mx[static_cast<std::size_t>(i)] = 0.5f * static_cast<float>(i);
    my[static_cast<std::size_t>(i)] = -0.25f * static_cast<float>(i);
  }
  test::h5::write_dsec_rectify_map(dir / "rectify_map.h5", s, mx, my);
  const ForwardMap m = load_dsec_rectify_map(dir / "rectify_map.h5", s);
  EXPECT_EQ(m.x, mx);
  EXPECT_EQ(m.y, my);
  try {
    (void)load_dsec_rectify_map(dir / "rectify_map.h5", {640, 480});
    FAIL();
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), AllOf(HasSubstr("rectify_map.h5"), HasSubstr("/rectify_map"), HasSubstr("(480, 640, 2)")));
  }
}

}  // namespace
}  // namespace esvo::io
