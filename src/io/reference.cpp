#include "esvo/io/reference.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

#include "esvo/common/error.hpp"
#include "esvo/common/logging.hpp"
#include "esvo/io/atomic_file.hpp"
#include "esvo/io/calibration.hpp"
#include "h5_util.hpp"

namespace esvo::io {
namespace fs = std::filesystem;

namespace {

// Rigid transform from a row-major 4x4; nullopt-like failure via the message.
bool to_se3(const Mat4& T, SE3* out, std::string* why) {
  if (!T.allFinite()) {
    *why = "non-finite entries";
    return false;
  }
  if (std::abs(T(3, 0)) > 1e-6 || std::abs(T(3, 1)) > 1e-6 || std::abs(T(3, 2)) > 1e-6 ||
      std::abs(T(3, 3) - 1.0) > 1e-6) {
    *why = "the last row is not [0 0 0 1]";
    return false;
  }
  const Mat3 R = T.topLeftCorner<3, 3>();
  const double err = (R * R.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
  if (err > 1e-4 || R.determinant() <= 0.0) {
    *why = fmt::format("the rotation block is not a rotation (|R Rᵀ - I|max = {:.3g})", err);
    return false;
  }
  *out = SE3(SO3(Eigen::Quaterniond(R).normalized()), T.topRightCorner<3, 1>());
  return true;
}

}  // namespace

Trajectory load_mvsec_gt(const fs::path& path) {
  const h5::Hid f = h5::open_file(path);
  h5::DatasetShape ps;
  h5::DatasetShape ts;
  const std::vector<double> pose = h5::read_all_f64(f.get(), path, "/davis/left/pose", &ps);
  const std::vector<double> t_s = h5::read_all_f64(f.get(), path, "/davis/left/pose_ts", &ts);
  if (ps.type_class != H5T_FLOAT || ps.dims.size() != 3 || ps.dims[1] != 4 || ps.dims[2] != 4) {
    throw IoError(
        fmt::format("{}: dataset /davis/left/pose is {}, expected float64 (N, 4, 4)", path.string(), ps.describe()));
  }
  if (ts.type_class != H5T_FLOAT || ts.dims.size() != 1 || ts.dims[0] != ps.dims[0]) {
    throw IoError(fmt::format("{}: dataset /davis/left/pose_ts is {}, expected float64 ({},) like the poses",
                              path.string(), ts.describe(), ps.dims[0]));
  }
  Trajectory traj;
  const std::size_t n = t_s.size();
  traj.t_ns.reserve(n);
  traj.poses.reserve(n);
  std::size_t skipped = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Mat4 T;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) T(r, c) = pose[16 * i + static_cast<std::size_t>(4 * r + c)];
    }
    if (!std::isfinite(t_s[i]) || !T.allFinite()) {
      ++skipped;
      continue;
    }
    SE3 pose_i;
    std::string why;
    if (!to_se3(T, &pose_i, &why)) {
      throw DataError(fmt::format("{}: dataset /davis/left/pose row {}: {}", path.string(), i, why));
    }
    const std::int64_t t_ns = std::llround(t_s[i] * 1e6) * 1000;
    if (!traj.t_ns.empty() && t_ns < traj.t_ns.back()) {
      throw DataError(fmt::format("{}: dataset /davis/left/pose_ts row {}: t = {:.6f} s is before the previous pose",
                                  path.string(), i, t_s[i]));
    }
    traj.t_ns.push_back(t_ns);
    traj.poses.push_back(pose_i);
  }
  if (skipped > 0) logger().warn("{}: skipped {} poses with non-finite values", path.string(), skipped);
  if (traj.empty()) throw DataError(fmt::format("{}: no valid pose in /davis/left/pose", path.string()));
  return traj;
}

Trajectory load_reference(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw IoError(fmt::format("{}: reference file not found", path.string()));
  if (h5::has_hdf5_signature(path)) return load_mvsec_gt(path);
  Trajectory t = read_tum(path);
  if (t.empty()) throw DataError(fmt::format("{}: the reference trajectory has no pose", path.string()));
  return t;
}

SE3 load_ref_extrinsic(const std::string& spec, const fs::path& calibration_path) {
  if (spec.empty()) return SE3();
  if (spec.starts_with("calib:")) {
    const std::string key = spec.substr(6);
    if (key != "T_10") {
      throw IoError(fmt::format("ref_extrinsic '{}': unknown calibration key (supported: calib:T_10)", spec));
    }
    if (calibration_path.empty()) {
      throw IoError(
          fmt::format("ref_extrinsic '{}' needs a DSEC cam_to_cam.yaml calibration, but none was found", spec));
    }
    return load_dsec_cam_to_cam(calibration_path).T_10;
  }
  const fs::path path(spec);
  const std::string text = read_file(path);
  std::vector<double> v;
  std::size_t pos = 0;
  int line_no = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    ++line_no;
    if (const auto hash = line.find('#'); hash != std::string_view::npos) line = line.substr(0, hash);
    std::size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == ',' || line[i] == '\r' ||
                                 line[i] == '[' || line[i] == ']' || line[i] == ';')) {
        ++i;
      }
      if (i >= line.size()) break;
      double d = 0.0;
      const auto [p, ec] = std::from_chars(line.data() + i, line.data() + line.size(), d);
      if (ec != std::errc()) {
        throw IoError(fmt::format("{}:{}: '{}' is not a number (expected 16 numbers of a row-major 4x4 T_ref_cam)",
                                  path.string(), line_no, line.substr(i, line.find_first_of(" \t,", i) - i)));
      }
      v.push_back(d);
      i = static_cast<std::size_t>(p - line.data());
    }
  }
  if (v.size() != 16) {
    throw IoError(
        fmt::format("{}: found {} numbers, expected 16 (a row-major 4x4 T_ref_cam)", path.string(), v.size()));
  }
  Mat4 T;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  }
  SE3 out;
  std::string why;
  if (!to_se3(T, &out, &why))
    throw DataError(fmt::format("{}: T_ref_cam is not a rigid transform: {}", path.string(), why));
  return out;
}

double path_length_m(const Trajectory& trajectory) {
  double len = 0.0;
  for (std::size_t i = 1; i < trajectory.poses.size(); ++i) {
    len += (trajectory.poses[i].translation() - trajectory.poses[i - 1].translation()).norm();
  }
  return len;
}

}  // namespace esvo::io
