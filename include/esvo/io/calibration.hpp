#pragma once
// Stereo calibration files and official rectification maps of MVSEC and DSEC -> esvo::StereoRig.
//
// MVSEC Kalibr camchain (camchain-imucam-<scene>.yaml): cam0 = left DAVIS, cam1 = right DAVIS;
//   intrinsics [fu, fv, pu, pv], distortion_model equidistant (radtan and none accepted too),
//   resolution [w, h]; cam1.T_cn_cnm1 = T_right_left; rectification_matrix = R_rect_*;
//   K_rect = projection_matrix[:, :3] (must agree between cam0 and cam1);
//   baseline_m = -P1[0,3] / P1[0,0]; rect_size = cam0 resolution.
// DSEC cam_to_cam.yaml: cam0 = left event camera, cam3 = right event camera (radtan);
//   T_right_left = T_30 = T_32 T_21 T_10 (extrinsics.T_XY maps camY into camX); R_rect0 / R_rect3;
//   K_rect and rect_size = intrinsics.camRect0; baseline_m = -(R_rect3 t_30).x.
//
// Every problem throws IoError "<file>: <key>: <what is wrong>" (missing key, wrong shape, a matrix
// that is not a rotation, a bottom row that is not [0 0 0 1], inconsistent projection matrices).

#include <filesystem>
#include <string>
#include <vector>

#include "esvo/geometry/stereo_rig.hpp"

namespace esvo::io {

[[nodiscard]] StereoRig load_mvsec_camchain(const std::filesystem::path& path);

struct DsecCalibration {
  StereoRig rig;
  SE3 T_10;  // left event camera (cam0) -> left frame camera (cam1): the `calib:T_10` extrinsic
};
[[nodiscard]] DsecCalibration load_dsec_cam_to_cam(const std::filesystem::path& path);

// Detects the format (a `cam0` with `T_cn_cnm1`-style Kalibr keys vs DSEC's `intrinsics`/`extrinsics`).
[[nodiscard]] StereoRig load_stereo_calibration(const std::filesystem::path& path);

// A forward rectification map raw -> rect of one camera: for raw pixel (x, y), index y * w + x.
struct ForwardMap {
  SensorSize size;  // raw sensor size
  std::vector<float> x;
  std::vector<float> y;
};

// MVSEC *_x_map.txt and *_y_map.txt: `size.height_px` lines of `size.width_px` numbers each.
[[nodiscard]] ForwardMap load_mvsec_map(const std::filesystem::path& x_file, const std::filesystem::path& y_file,
                                        SensorSize size);
// DSEC rectify_map.h5: dataset rectify_map (H, W, 2), [..., 0] = x_rect, [..., 1] = y_rect.
[[nodiscard]] ForwardMap load_dsec_rectify_map(const std::filesystem::path& path, SensorSize size);

// The lookup table of one camera of `rig` using an official forward map.
[[nodiscard]] RectificationLut make_lut(const StereoRig& rig, CameraId camera, ForwardMap map);

}  // namespace esvo::io
