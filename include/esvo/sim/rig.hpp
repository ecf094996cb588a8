#pragma once
// The simulated stereo rig: the two raw event cameras, their relative pose and a consistent
// rectification (R_rect_right R_right_left R_rect_leftᵀ = I), plus what the DSEC calibration file
// needs about the two frame cameras (cam1, cam2).
//
// mvsec / dsec rigs use the real calibrations (MVSEC indoor_flying camchain; DSEC zurich_city_04
// cam_to_cam.yaml; data_manifest/README.md). The pinhole rig (tests) is rectified with
// make_rectified_rig; its DSEC frame cameras are plausible made-up values, consistent by construction.

#include "esvo/geometry/stereo_rig.hpp"
#include "esvo/sim/options.hpp"

namespace esvo::sim {

struct RigCalibration {
  StereoRig rig;  // left = cam0 (event left), right = cam1 (MVSEC) / cam3 (DSEC)
  // DSEC frame cameras: cam1 (left), cam2 (right), rectified to camRect1/camRect2 with K_rect_frames.
  CameraModel frame_left;
  CameraModel frame_right;
  SE3 T_10;  // cam0 -> cam1
  SE3 T_21;  // cam1 -> cam2   (T_32 = T_30 T_10⁻¹ T_21⁻¹ with T_30 = rig.T_right_left)
  SO3 R_rect1;
  SO3 R_rect2;
  PinholeIntrinsics K_rect_frames;
  SensorSize frame_rect_size;
  [[nodiscard]] SE3 T_32() const noexcept { return rig.T_right_left * T_10.inverse() * T_21.inverse(); }
  // Frame-pair baseline |t_21| [m].
  [[nodiscard]] double frame_baseline_m() const noexcept { return T_21.translation().norm(); }
};

// The rig of `options` (kind, lens, extra right-camera rotation; see RigOptions). Throws ConfigError
// for invalid pinhole parameters, a lens the rig cannot have, or a rotation that is not three numbers.
[[nodiscard]] RigCalibration make_rig(const RigOptions& options);

}  // namespace esvo::sim
