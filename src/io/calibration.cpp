#include "esvo/io/calibration.hpp"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <charconv>
#include <cmath>
#include <optional>

#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "h5_util.hpp"

namespace esvo::io {
namespace {
namespace fs = std::filesystem;

constexpr double kRotationTol = 1e-5;

class Yaml {
 public:
  explicit Yaml(const fs::path& path) : path_(path) {
    const std::string text = read_file(path);
    try {
      root_ = YAML::Load(text);
    } catch (const YAML::Exception& e) {
      throw IoError(fmt::format("{}: not valid YAML ({})", path.string(), e.what()));
    }
    if (!root_.IsMap()) throw IoError(fmt::format("{}: expected a YAML mapping at the top level", path.string()));
  }
  [[nodiscard]] const YAML::Node& root() const noexcept { return root_; }
  [[nodiscard]] const fs::path& path() const noexcept { return path_; }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw IoError(fmt::format("{}: {}: {}", path_.string(), key, what));
  }

  // Node at a dotted key ("cam1.T_cn_cnm1").
  [[nodiscard]] YAML::Node at(const std::string& key) const {
    auto n = find(root_, key, 0);
    if (!n) fail(key, "missing");
    return *n;
  }
  [[nodiscard]] bool has(const std::string& key) const { return find(root_, key, 0).has_value(); }

  [[nodiscard]] double number(const YAML::Node& n, const std::string& key) const {
    try {
      const double v = n.as<double>();
      if (!std::isfinite(v)) fail(key, "value is not finite");
      return v;
    } catch (const YAML::Exception&) {
      fail(key, "expected a number");
    }
  }
  [[nodiscard]] std::string text(const std::string& key) const {
    try {
      return at(key).as<std::string>();
    } catch (const YAML::Exception&) {
      fail(key, "expected a string");
    }
  }
  // A flat list of `n` numbers.
  [[nodiscard]] std::vector<double> vec(const std::string& key, std::size_t n) const {
    const YAML::Node node = at(key);
    if (!node.IsSequence() || node.size() != n) fail(key, fmt::format("expected a list of {} numbers", n));
    std::vector<double> v(n);
    for (std::size_t i = 0; i < n; ++i) v[i] = number(node[i], key);
    return v;
  }
  // A rows x cols matrix as a list of rows.
  [[nodiscard]] Eigen::MatrixXd mat(const std::string& key, int rows, int cols) const {
    const YAML::Node node = at(key);
    const std::string shape =
        fmt::format("expected a {}x{} matrix (a list of {} rows of {} numbers)", rows, cols, rows, cols);
    if (!node.IsSequence() || node.size() != static_cast<std::size_t>(rows)) fail(key, shape);
    Eigen::MatrixXd m(rows, cols);
    for (int r = 0; r < rows; ++r) {
      const YAML::Node row = node[static_cast<std::size_t>(r)];
      if (!row.IsSequence() || row.size() != static_cast<std::size_t>(cols)) fail(key, shape);
      for (int c = 0; c < cols; ++c) m(r, c) = number(row[static_cast<std::size_t>(c)], key);
    }
    return m;
  }
  [[nodiscard]] SO3 rotation(const std::string& key) const { return to_rotation(mat(key, 3, 3), key); }
  [[nodiscard]] SO3 to_rotation(const Mat3& R, const std::string& key) const {
    const double err = (R * R.transpose() - Mat3::Identity()).cwiseAbs().maxCoeff();
    if (err > kRotationTol || R.determinant() <= 0.0) {
      fail(key, fmt::format("not a rotation matrix (|R Rᵀ - I|max = {:.3g}, det = {:.6f})", err, R.determinant()));
    }
    return SO3(Eigen::Quaterniond(R).normalized());
  }
  [[nodiscard]] SE3 transform(const std::string& key) const {
    const Eigen::MatrixXd T = mat(key, 4, 4);
    if (std::abs(T(3, 0)) > 1e-9 || std::abs(T(3, 1)) > 1e-9 || std::abs(T(3, 2)) > 1e-9 ||
        std::abs(T(3, 3) - 1.0) > 1e-9) {
      fail(key, "the last row of a rigid transform must be [0, 0, 0, 1]");
    }
    return {to_rotation(T.topLeftCorner<3, 3>(), key), T.topRightCorner<3, 1>()};
  }

  [[nodiscard]] SensorSize resolution(const std::string& key) const {
    const auto r = vec(key, 2);
    if (r[0] < 1 || r[1] < 1 || r[0] > 65535 || r[1] > 65535 || r[0] != std::floor(r[0]) || r[1] != std::floor(r[1])) {
      fail(key, "expected [width, height] in pixels");
    }
    return {static_cast<int>(r[0]), static_cast<int>(r[1])};
  }

  [[nodiscard]] CameraModel camera(const std::string& cam, const std::string& k_key, bool kalibr) const {
    const SensorSize size = resolution(cam + ".resolution");
    const auto k = vec(cam + "." + k_key, 4);
    if (!(k[0] > 0 && k[1] > 0)) fail(cam + "." + k_key, "focal lengths must be positive");
    const std::string model_key = cam + ".distortion_model";
    const std::string model = has(model_key) ? text(model_key) : (kalibr ? "" : "none");
    DistortionModel dm = DistortionModel::None;
    if (model == "equidistant" || model == "fisheye") {
      dm = DistortionModel::Equidistant;
    } else if (model == "radtan" || model == "plumb_bob") {
      dm = DistortionModel::RadTan;
    } else if (model == "none") {
      dm = DistortionModel::None;
    } else {
      fail(model_key, fmt::format("unknown distortion model '{}' (expected equidistant, radtan or none)", model));
    }
    std::array<double, 4> d{};
    if (dm != DistortionModel::None) {
      const auto dv = vec(cam + ".distortion_coeffs", 4);
      std::copy(dv.begin(), dv.end(), d.begin());
    }
    try {
      return CameraModel(size, {k[0], k[1], k[2], k[3]}, dm, d);
    } catch (const Error& e) {
      fail(cam, e.what());
    }
  }

 private:
  // Looks up key[pos..] below `n` through const nodes (operator[] on a const node never inserts).
  static std::optional<YAML::Node> find(const YAML::Node& n, const std::string& key, std::size_t pos) {
    if (!n.IsMap()) return std::nullopt;
    const std::size_t dot = std::min(key.find('.', pos), key.size());
    const YAML::Node child = n[key.substr(pos, dot - pos)];
    if (!child) return std::nullopt;
    if (dot == key.size()) return child;
    return find(child, key, dot + 1);
  }

  fs::path path_;
  YAML::Node root_;
};

}  // namespace

StereoRig load_mvsec_camchain(const fs::path& path) {
  const Yaml y(path);
  StereoRig rig;
  rig.left = y.camera("cam0", "intrinsics", true);
  rig.right = y.camera("cam1", "intrinsics", true);
  rig.T_right_left = y.transform("cam1.T_cn_cnm1");
  rig.R_rect_left = y.rotation("cam0.rectification_matrix");
  rig.R_rect_right = y.rotation("cam1.rectification_matrix");
  const Eigen::MatrixXd P0 = y.mat("cam0.projection_matrix", 3, 4);
  const Eigen::MatrixXd P1 = y.mat("cam1.projection_matrix", 3, 4);
  if ((P0.leftCols<3>() - P1.leftCols<3>()).cwiseAbs().maxCoeff() > 1e-6 * std::abs(P0(0, 0))) {
    y.fail("cam1.projection_matrix", "the rectified intrinsics P[:, :3] differ from cam0's");
  }
  if (!(P0(0, 0) > 0 && P0(1, 1) > 0) || std::abs(P0(0, 1)) > 1e-9 || std::abs(P0(1, 0)) > 1e-9 ||
      std::abs(P0(2, 2) - 1.0) > 1e-9) {
    y.fail("cam0.projection_matrix", "expected [[f, 0, cx, 0], [0, f, cy, 0], [0, 0, 1, 0]]");
  }
  rig.K_rect = {P0(0, 0), P0(1, 1), P0(0, 2), P0(1, 2)};
  rig.rect_size = rig.left.size();
  rig.baseline_m = -P1(0, 3) / P1(0, 0);
  if (!(rig.baseline_m > 0.0)) {
    y.fail("cam1.projection_matrix", fmt::format("baseline -P1[0,3]/P1[0,0] = {} m must be positive", rig.baseline_m));
  }
  if (rig.rectification_error() > 1e-3) {
    y.fail(
        "cam1.rectification_matrix",
        fmt::format("inconsistent with T_cn_cnm1: |R_rect1 R_10 R_rect0ᵀ - I|max = {:.3g}", rig.rectification_error()));
  }
  return rig;
}

DsecCalibration load_dsec_cam_to_cam(const fs::path& path) {
  const Yaml y(path);
  DsecCalibration c;
  StereoRig& rig = c.rig;
  rig.left = y.camera("intrinsics.cam0", "camera_matrix", false);
  rig.right = y.camera("intrinsics.cam3", "camera_matrix", false);
  c.T_10 = y.transform("extrinsics.T_10");
  const SE3 T_21 = y.transform("extrinsics.T_21");
  const SE3 T_32 = y.transform("extrinsics.T_32");
  rig.T_right_left = T_32 * T_21 * c.T_10;
  rig.R_rect_left = y.rotation("extrinsics.R_rect0");
  rig.R_rect_right = y.rotation("extrinsics.R_rect3");
  const auto k = y.vec("intrinsics.camRect0.camera_matrix", 4);
  rig.K_rect = {k[0], k[1], k[2], k[3]};
  rig.rect_size = y.resolution("intrinsics.camRect0.resolution");
  const Vec3 t_rect = rig.R_rect_right * rig.T_right_left.translation();
  rig.baseline_m = -t_rect.x();
  if (!(rig.baseline_m > 0.0)) {
    y.fail("extrinsics", fmt::format("rectified baseline -(R_rect3 t_30).x = {} m must be positive", rig.baseline_m));
  }
  if (rig.rectification_error() > 1e-3) {
    y.fail("extrinsics.R_rect3",
           fmt::format("inconsistent with T_32 T_21 T_10: |R_rect3 R_30 R_rect0ᵀ - I|max = {:.3g}",
                       rig.rectification_error()));
  }
  return c;
}

StereoRig load_stereo_calibration(const fs::path& path) {
  const Yaml y(path);
  if (y.has("intrinsics") && y.has("extrinsics")) return load_dsec_cam_to_cam(path).rig;
  if (y.has("cam0") && y.has("cam1")) return load_mvsec_camchain(path);
  y.fail("cam0", "neither a Kalibr camchain (cam0, cam1) nor a DSEC cam_to_cam.yaml (intrinsics, extrinsics)");
}

namespace {

std::vector<float> read_map_text(const fs::path& path, SensorSize size) {
  const std::string text = read_file(path);
  std::vector<float> v;
  v.reserve(static_cast<std::size_t>(size.width_px) * static_cast<std::size_t>(size.height_px));
  std::size_t pos = 0;
  int line = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    const char* p = text.data() + pos;
    const char* e = text.data() + end;
    int count = 0;
    while (p < e) {
      while (p < e && (*p == ' ' || *p == '\t' || *p == '\r' || *p == ',')) ++p;
      if (p >= e) break;
      float f = 0.0f;
      const auto [q, ec] = std::from_chars(p, e, f);
      if (ec != std::errc() || !std::isfinite(f)) {
        throw IoError(fmt::format("{}:{}: value {} is not a finite number", path.string(), line + 1, count + 1));
      }
      v.push_back(f);
      ++count;
      p = q;
    }
    pos = end + 1;
    if (count == 0) continue;  // blank line
    ++line;
    if (count != size.width_px) {
      throw IoError(fmt::format("{}:{}: expected {} values per line (sensor width), found {}", path.string(), line,
                                size.width_px, count));
    }
  }
  if (line != size.height_px) {
    throw IoError(fmt::format("{}: expected {} lines (sensor height), found {}", path.string(), size.height_px, line));
  }
  return v;
}

}  // namespace

ForwardMap load_mvsec_map(const fs::path& x_file, const fs::path& y_file, SensorSize size) {
  ForwardMap m;
  m.size = size;
  m.x = read_map_text(x_file, size);
  m.y = read_map_text(y_file, size);
  return m;
}

ForwardMap load_dsec_rectify_map(const fs::path& path, SensorSize size) {
  const h5::Hid f = h5::open_file(path);
  h5::DatasetShape s;
  const std::vector<float> flat = h5::read_all_f32(f.get(), path, "/rectify_map", &s);
  if (s.type_class != H5T_FLOAT || s.dims.size() != 3 || s.dims[0] != static_cast<hsize_t>(size.height_px) ||
      s.dims[1] != static_cast<hsize_t>(size.width_px) || s.dims[2] != 2) {
    throw IoError(fmt::format("{}: dataset /rectify_map is {}, expected float ({}, {}, 2)", path.string(), s.describe(),
                              size.height_px, size.width_px));
  }
  ForwardMap m;
  m.size = size;
  const std::size_t n = flat.size() / 2;
  m.x.resize(n);
  m.y.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    m.x[i] = flat[2 * i];
    m.y[i] = flat[2 * i + 1];
    if (!std::isfinite(m.x[i]) || !std::isfinite(m.y[i])) {
      throw IoError(fmt::format("{}: dataset /rectify_map has a non-finite entry at pixel ({}, {})", path.string(),
                                i % static_cast<std::size_t>(size.width_px),
                                i / static_cast<std::size_t>(size.width_px)));
    }
  }
  return m;
}

RectificationLut make_lut(const StereoRig& rig, CameraId camera, ForwardMap map) {
  const CameraModel& raw = camera == CameraId::Left ? rig.left : rig.right;
  const SO3& R = camera == CameraId::Left ? rig.R_rect_left : rig.R_rect_right;
  if (map.size != raw.size()) {
    throw IoError(fmt::format("rectification map is {}x{} but the {} camera is {}x{}", map.size.width_px,
                              map.size.height_px, camera == CameraId::Left ? "left" : "right", raw.size().width_px,
                              raw.size().height_px));
  }
  return RectificationLut::with_forward_map(raw, R, rig.K_rect, rig.rect_size, std::move(map.x), std::move(map.y));
}

}  // namespace esvo::io
