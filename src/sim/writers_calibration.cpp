// Calibration and rectification-map files of the simulated sequences (MVSEC camchain and maps, DSEC
// cam_to_cam.yaml and rectify_map.h5), in the datasets' own layouts.
#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "esvo/io/atomic_file.hpp"
#include "esvo/sim/writers.hpp"
#include "h5_detail.hpp"

namespace esvo::sim {
namespace {

std::string num(double v) { return fmt::format("{}", v); }

// Kalibr flow-style rows: "  - [a, b, c, d]".
std::string flow_matrix(const Eigen::MatrixXd& M, const std::string& indent) {
  std::string s;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    s += indent + "- [";
    for (Eigen::Index c = 0; c < M.cols(); ++c) s += (c ? ", " : "") + num(M(r, c));
    s += "]\n";
  }
  return s;
}

std::string flow_list(const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i]);
  return s + "]";
}

// DSEC block style: "- - a\n  - b" per row, with `indent` before every line.
std::string block_matrix(const Eigen::MatrixXd& M, const std::string& indent) {
  std::string s;
  for (Eigen::Index r = 0; r < M.rows(); ++r) {
    for (Eigen::Index c = 0; c < M.cols(); ++c) s += indent + (c == 0 ? "- - " : "  - ") + num(M(r, c)) + "\n";
  }
  return s;
}

std::string block_list(const std::vector<double>& v, const std::string& indent) {
  std::string s;
  for (double x : v) s += indent + "- " + num(x) + "\n";
  return s;
}

std::string distortion_for_kalibr(const CameraModel& c) {
  // Kalibr names: equidistant (k1..k4) or radtan (k1 k2 p1 p2); an undistorted camera is written as
  // equidistant with zero coefficients (identical mapping).
  return c.distortion() == DistortionModel::RadTan ? "radtan" : "equidistant";
}

Mat4 identity4() { return Mat4::Identity(); }

}  // namespace

std::string mvsec_camchain_yaml(const RigCalibration& rc) {
  const StereoRig& r = rc.rig;
  // T_cam_imu of the real MVSEC left DAVIS; the right one is T_right_left · T_left_imu.
  Mat4 T0_imu = identity4();
  T0_imu << 0.9998771896957381, -0.015128404695721132, -0.004091075349566317, -0.002760732198752687,
      0.015081690576531692, 0.9998233340761795, -0.011217987615716542, -0.001652095229536009, 0.004260062852482415,
      0.011154909598696812, 0.99992871, -0.017829494499329843, 0, 0, 0, 1;
  const Mat4 T1_imu = r.T_right_left.matrix() * T0_imu;
  Eigen::Matrix<double, 3, 4> P0 = Eigen::Matrix<double, 3, 4>::Zero(), P1;
  P0.leftCols<3>() = r.K_rect.matrix();
  P1 = P0;
  P1(0, 3) = -r.K_rect.fx * r.baseline_m;
  std::string s;
  s += "# Simulated by esvo-cli simulate (Kalibr camchain layout of MVSEC's camchain-imucam-*.yaml).\n";
  s += "cam0:\n";
  s += "  # Transform that takes a point in the left DAVIS IMU frame to the left DAVIS camera frame.\n";
  s += "  T_cam_imu:\n" + flow_matrix(T0_imu, "  ");
  s += "  projection_matrix:\n" + flow_matrix(P0, "  ");
  s += "  rectification_matrix:\n" + flow_matrix(r.R_rect_left.matrix(), "  ");
  s += "  camera_model: pinhole\n";
  const auto& c0 = r.left;
  s += "  distortion_coeffs: " + flow_list({c0.coeffs()[0], c0.coeffs()[1], c0.coeffs()[2], c0.coeffs()[3]}) + "\n";
  s += "  distortion_model: " + distortion_for_kalibr(c0) + "\n";
  s += "  intrinsics: " + flow_list({c0.intrinsics().fx, c0.intrinsics().fy, c0.intrinsics().cx, c0.intrinsics().cy}) +
       "\n";
  s += fmt::format("  resolution: [{}, {}]\n", c0.size().width_px, c0.size().height_px);
  s += "  rostopic: /davis/left/image_raw\n";
  s += "cam1:\n";
  s += "  # Transform that takes a point in the left DAVIS IMU frame to the right DAVIS camera frame.\n";
  s += "  T_cam_imu:\n" + flow_matrix(T1_imu, "  ");
  s += "  # Transform that takes a point in the left DAVIS camera frame to the right DAVIS camera frame.\n";
  s += "  T_cn_cnm1:\n" + flow_matrix(r.T_right_left.matrix(), "  ");
  s += "  projection_matrix:\n" + flow_matrix(P1, "  ");
  s += "  rectification_matrix:\n" + flow_matrix(r.R_rect_right.matrix(), "  ");
  s += "  camera_model: pinhole\n";
  const auto& c1 = r.right;
  s += "  distortion_coeffs: " + flow_list({c1.coeffs()[0], c1.coeffs()[1], c1.coeffs()[2], c1.coeffs()[3]}) + "\n";
  s += "  distortion_model: " + distortion_for_kalibr(c1) + "\n";
  s += "  intrinsics: " + flow_list({c1.intrinsics().fx, c1.intrinsics().fy, c1.intrinsics().cx, c1.intrinsics().cy}) +
       "\n";
  s += fmt::format("  resolution: [{}, {}]\n", c1.size().width_px, c1.size().height_px);
  s += "  rostopic: /davis/right/image_raw\n";
  return s;
}

std::string dsec_cam_to_cam_yaml(const RigCalibration& rc) {
  const StereoRig& r = rc.rig;
  auto raw_cam = [](const std::string& key, const char* type, const char* loc, const CameraModel& c, const Mat4* T) {
    std::string s = "  " + key + ":\n";
    s += std::string("    camera_type: ") + type + "\n";
    s += std::string("    camera_location: ") + loc + "\n";
    s += "    is_rectified: false\n";
    if (T != nullptr) s += "    T_cn_cnm1:\n" + block_matrix(*T, "    ");
    s += "    camera_model: pinhole\n";
    s += "    distortion_coeffs:\n" + block_list({c.coeffs()[0], c.coeffs()[1], c.coeffs()[2], c.coeffs()[3]}, "    ");
    s += "    distortion_model: radtan\n";
    s += "    resolution:\n" + block_list({double(c.size().width_px), double(c.size().height_px)}, "    ");
    s += "    camera_matrix:\n" +
         block_list({c.intrinsics().fx, c.intrinsics().fy, c.intrinsics().cx, c.intrinsics().cy}, "    ");
    return s;
  };
  auto rect_cam = [](const std::string& key, const char* type, const char* loc, const PinholeIntrinsics& K,
                     SensorSize size) {
    std::string s = "  " + key + ":\n";
    s += std::string("    camera_type: ") + type + "\n";
    s += std::string("    camera_location: ") + loc + "\n";
    s += "    is_rectified: true\n";
    s += "    camera_model: pinhole\n";
    s += "    camera_matrix:\n" + block_list({K.fx, K.fy, K.cx, K.cy}, "    ");
    s += "    resolution:\n" + block_list({double(size.width_px), double(size.height_px)}, "    ");
    return s;
  };
  if (r.left.distortion() == DistortionModel::Equidistant || r.right.distortion() == DistortionModel::Equidistant) {
    throw ConfigError("sim options", {{"/rig/kind", "the DSEC layout stores radtan cameras; this rig is equidistant"}});
  }
  const Mat4 T10 = rc.T_10.matrix(), T21 = rc.T_21.matrix(), T32 = rc.T_32().matrix();
  // OpenCV Q for rectified pairs sharing K: [1 0 0 -cx; 0 1 0 -cy; 0 0 0 f; 0 0 1/B 0] (DSEC's sign).
  auto Q = [](const PinholeIntrinsics& K, double B) {
    Mat4 q = Mat4::Zero();
    q(0, 0) = 1.0;
    q(0, 3) = -K.cx;
    q(1, 1) = 1.0;
    q(1, 3) = -K.cy;
    q(2, 3) = K.fx;
    q(3, 2) = 1.0 / B;
    return q;
  };
  std::string s = "intrinsics:\n";
  s += raw_cam("cam0", "event", "left", r.left, nullptr);
  s += rect_cam("camRect0", "event", "left", r.K_rect, r.rect_size);
  s += raw_cam("cam1", "frame", "left", rc.frame_left, &T10);
  s += rect_cam("camRect1", "frame", "left", rc.K_rect_frames, rc.frame_rect_size);
  s += raw_cam("cam2", "frame", "right", rc.frame_right, &T21);
  s += rect_cam("camRect2", "frame", "right", rc.K_rect_frames, rc.frame_rect_size);
  s += raw_cam("cam3", "event", "right", r.right, &T32);
  s += rect_cam("camRect3", "event", "right", r.K_rect, r.rect_size);
  s += "extrinsics:\n";
  s += "  T_10:\n" + block_matrix(T10, "  ");
  s += "  T_21:\n" + block_matrix(T21, "  ");
  s += "  T_32:\n" + block_matrix(T32, "  ");
  s += "  R_rect0:\n" + block_matrix(r.R_rect_left.matrix(), "  ");
  s += "  R_rect1:\n" + block_matrix(rc.R_rect1.matrix(), "  ");
  s += "  R_rect2:\n" + block_matrix(rc.R_rect2.matrix(), "  ");
  s += "  R_rect3:\n" + block_matrix(r.R_rect_right.matrix(), "  ");
  s += "disparity_to_depth:\n";
  s += "  cams_03:\n" + block_matrix(Q(r.K_rect, r.baseline_m), "  ");
  s += "  cams_12:\n" + block_matrix(Q(rc.K_rect_frames, rc.frame_baseline_m()), "  ");
  return s;
}

std::string mvsec_map_text(const CameraModel& raw, const SO3& R_rect_raw, const PinholeIntrinsics& K_rect,
                           bool x_coordinate) {
  std::string s;
  const int w = raw.size().width_px, h = raw.size().height_px;
  s.reserve(static_cast<std::size_t>(w * h) * 10);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const auto p = rectify_point(raw, R_rect_raw, K_rect, Vec2(x, y));
      const double v = p ? (x_coordinate ? p->x() : p->y()) : std::numeric_limits<double>::quiet_NaN();
      if (x > 0) s += ' ';
      s += std::isfinite(v) ? fmt::format("{:.4f}", v) : std::string("nan");
    }
    s += '\n';
  }
  return s;
}

void write_dsec_rectify_map(const std::filesystem::path& path, const CameraModel& raw, const SO3& R_rect_raw,
                            const PinholeIntrinsics& K_rect) {
  const int w = raw.size().width_px, h = raw.size().height_px;
  std::vector<float> data(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 2);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const auto p = rectify_point(raw, R_rect_raw, K_rect, Vec2(x, y));
      const std::size_t i =
          (static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x)) * 2;
      data[i] = p ? static_cast<float>(p->x()) : std::numeric_limits<float>::quiet_NaN();
      data[i + 1] = p ? static_cast<float>(p->y()) : std::numeric_limits<float>::quiet_NaN();
    }
  }
  const auto temp = h5::temp_path(path);
  {
    h5::Handle f = h5::create_file(temp);
    h5::write_dataset(f.get(), "rectify_map", H5T_IEEE_F32LE, H5T_NATIVE_FLOAT,
                      {static_cast<hsize_t>(h), static_cast<hsize_t>(w), 2}, data.data(), path.string());
  }
  h5::commit(temp, path);
}

void write_mvsec_gt(const std::filesystem::path& path, const std::vector<std::int64_t>& t_abs_us,
                    const std::vector<SE3>& poses) {
  std::vector<double> pose_data;
  pose_data.reserve(poses.size() * 16);
  for (const SE3& T : poses) {
    const Mat4 M = T.matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) pose_data.push_back(M(r, c));
    }
  }
  std::vector<double> ts;
  ts.reserve(t_abs_us.size());
  for (std::int64_t t : t_abs_us) ts.push_back(static_cast<double>(t) / 1e6);
  const auto temp = h5::temp_path(path);
  {
    h5::Handle f = h5::create_file(temp);
    h5::Handle davis = h5::create_group(f.get(), "davis", path.string());
    h5::Handle left = h5::create_group(davis.get(), "left", path.string());
    const auto n = static_cast<hsize_t>(poses.size());
    h5::write_dataset(left.get(), "pose", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n, 4, 4}, pose_data.data(),
                      path.string());
    h5::write_dataset(left.get(), "pose_ts", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {n}, ts.data(), path.string());
  }
  h5::commit(temp, path);
}

}  // namespace esvo::sim
