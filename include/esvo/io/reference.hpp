#pragma once
// Reference (ground-truth) trajectories and the extrinsic that states which frame they describe.
//
//   TUM text (`t tx ty tz qx qy qz qw`, `#` comments): read_tum (trajectory_io.hpp), ns stamps exact.
//   MVSEC <seq>_gt.hdf5: davis/left/pose (N, 4, 4) float64 T_world_cam of the left DAVIS and
//     davis/left/pose_ts (N,) float64 seconds -> t_ns = llround(t_s * 1e6) * 1000 (the events' µs time
//     base, so that poses and events share one clock exactly). Rows with non-finite values are skipped
//     (counted in the log); a matrix that is not rigid, or decreasing stamps, is a DataError.
//
// The extrinsic T_ref_cam maps points of our camera frame (the raw left event camera) into the frame of
// the reference's body (README "Frames and time"):
//   ""             identity (the reference already describes the left event camera: MVSEC, simulator)
//   "calib:T_10"   from the DSEC cam_to_cam.yaml at `calibration_path`: cam0 (left event) -> cam1 (left
//                  frame camera), for references of the left frame camera (e.g. SOFT poses)
//   a file path    16 numbers, row-major 4x4, whitespace/commas, `#` comments; bottom row [0 0 0 1]

#include <filesystem>
#include <string>

#include "esvo/geometry/se3.hpp"
#include "esvo/io/trajectory_io.hpp"

namespace esvo::io {

[[nodiscard]] Trajectory load_mvsec_gt(const std::filesystem::path& path);

// Dispatches on content: an HDF5 file is read as MVSEC gt, anything else as TUM text.
[[nodiscard]] Trajectory load_reference(const std::filesystem::path& path);

// Throws IoError (unreadable file, bad spec, calibration without T_10) or DataError (not a rigid 4x4).
[[nodiscard]] SE3 load_ref_extrinsic(const std::string& spec, const std::filesystem::path& calibration_path);

// Sum of the distances between consecutive positions [m].
[[nodiscard]] double path_length_m(const Trajectory& trajectory);

}  // namespace esvo::io
