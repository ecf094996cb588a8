#pragma once
// Writers of simulated sequences in the exact layouts of MVSEC and DSEC (data_manifest/README.md) and
// the file names of README "Output formats" (`simulate`). Every file is written atomically (a
// temporary name in the same directory, then rename), HDF5 files with object time tracking off so
// that two runs with one seed give byte-identical files.
//
// MVSEC  <name>_data.hdf5      davis/{left,right}/events (N,4) float64 [x, y, t (Unix s), p (-1/+1)],
//                              contiguous. The final N is needed before the dataset can be created, so
//                              events are spooled to a temporary binary file per camera while the
//                              simulation runs (bounded memory) and copied in blocks by finish().
//        <name>_gt.hdf5        davis/left/pose (N,4,4) float64 T_world_cam (raw left), davis/left/pose_ts
//        camchain-imucam-<name>.yaml (Kalibr), <name>_{left,right}_{x,y}_map.txt (raw -> rect, 4 decimals)
// DSEC   events/{left,right}/events.h5: events/{x,y} uint16, events/p uint8 (0/1), events/t uint32 µs
//                              relative to t_offset (int64 scalar), ms_to_idx uint64; Blosc-zstd chunks
//                              (filter 32001, cd_values {0,0,0,0,5,1,5}, 1<<17 events), written in
//                              blocks into extendible datasets while the simulation runs.
//        events/{left,right}/rectify_map.h5 (rectify_map float32 (H,W,2), raw -> rect)
//        calibration/cam_to_cam.yaml (cam0..cam3, camRect0..3, T_10, T_21, T_32, R_rect0..3, Q matrices)

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "esvo/sim/rig.hpp"
#include "esvo/sim/simulator.hpp"

namespace esvo::sim {

// Clock of the first simulated µs: MVSEC indoor_flying1's first GT stamp (Unix µs), DSEC
// zurich_city_04_a's t_offset (µs).
inline constexpr std::int64_t kMvsecStartUs = 1'504'645'177'500'000;
inline constexpr std::int64_t kDsecTimeOffsetUs = 36'470'775'000;

enum class OutputFormat { Mvsec, Dsec };

class SequenceWriter : public EventSink {
 public:
  // Writes everything that is not streamed (calibration, maps, the dataset's own GT file) and
  // closes / renames the event files. Call once, after the simulation.
  virtual void finish(const std::vector<std::int64_t>& gt_t_us, const std::vector<SE3>& gt_poses) = 0;
  // Absolute µs of simulated time 0 (the clock that groundtruth.tum and sim.json use).
  [[nodiscard]] virtual std::int64_t time_origin_us() const noexcept = 0;
};

// Throws IoError if files cannot be created (or the Blosc filter is unavailable for DSEC).
[[nodiscard]] std::unique_ptr<SequenceWriter> make_mvsec_writer(const std::filesystem::path& dir,
                                                                const std::string& name, const RigCalibration& rig,
                                                                std::int64_t t0_us = kMvsecStartUs);
[[nodiscard]] std::unique_ptr<SequenceWriter> make_dsec_writer(const std::filesystem::path& dir,
                                                               const RigCalibration& rig, std::int64_t duration_us,
                                                               std::int64_t t_offset_us = kDsecTimeOffsetUs);

// Single files (the sequence writers call these; tests too).
[[nodiscard]] std::string mvsec_camchain_yaml(const RigCalibration& rig);
[[nodiscard]] std::string dsec_cam_to_cam_yaml(const RigCalibration& rig);
// 260 lines x 346 values (sensor rows x columns) of the rectified x (or y) of every raw pixel.
[[nodiscard]] std::string mvsec_map_text(const CameraModel& raw, const SO3& R_rect_raw, const PinholeIntrinsics& K_rect,
                                         bool x_coordinate);
void write_dsec_rectify_map(const std::filesystem::path& path, const CameraModel& raw, const SO3& R_rect_raw,
                            const PinholeIntrinsics& K_rect);
void write_mvsec_gt(const std::filesystem::path& path, const std::vector<std::int64_t>& t_abs_us,
                    const std::vector<SE3>& poses);

}  // namespace esvo::sim
