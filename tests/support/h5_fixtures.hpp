#pragma once
// Generic HDF5 C-API helpers for crafting test files: datasets of any dtype and shape (optionally
// chunked and Blosc-zstd compressed), scalars, and damaged files (truncated, overwritten bytes). Plus
// writers of the exact MVSEC / DSEC layouts used by the io tests and benchmarks.

#include <hdf5.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/geometry/types.hpp"

namespace esvo::test::h5 {

// Storage of a written dataset.
struct Layout {
  hsize_t chunk_rows = 0;  // 0: contiguous
  bool blosc = false;      // Blosc (filter 32001) with zstd, clevel 5, shuffle; needs chunk_rows > 0
};

// An HDF5 file created (truncating) for writing; closed by the destructor.
class Writer {
 public:
  explicit Writer(const std::filesystem::path& path);
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;
  ~Writer();
  [[nodiscard]] hid_t id() const noexcept { return file_; }

  // Writes `data` (memory type `mem_type`, e.g. H5T_NATIVE_DOUBLE) as dataset `name` of stored type
  // `file_type` (e.g. H5T_IEEE_F64LE, H5T_STD_U16LE) and shape `dims`; groups are created as needed.
  void write(const std::string& name, hid_t file_type, hid_t mem_type, const std::vector<hsize_t>& dims,
             const void* data, Layout layout = Layout());
  // A rank-0 scalar.
  void write_scalar(const std::string& name, hid_t file_type, hid_t mem_type, const void* value);

  void write_f64(const std::string& name, const std::vector<hsize_t>& dims, const std::vector<double>& v,
                 Layout layout = Layout()) {
    write(name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, v.data(), layout);
  }

 private:
  hid_t file_ = -1;
};

// True if this process can write and read Blosc-compressed datasets.
[[nodiscard]] bool blosc_available();

// Keeps only the first `size` bytes of a file.
void truncate_file(const std::filesystem::path& path, std::uintmax_t size);
// Overwrites `count` bytes at `offset` with `value`.
void overwrite_bytes(const std::filesystem::path& path, std::uintmax_t offset, std::size_t count, char value);

// ---- exact dataset layouts --------------------------------------------------------------------------

// One MVSEC row [x, y, t (s), p].
using MvsecRow = std::array<double, 4>;
// MVSEC <seq>_data.hdf5: davis/{left,right}/events float64 (N, 4), contiguous.
void write_mvsec_data(const std::filesystem::path& path, const std::vector<MvsecRow>& left,
                      const std::vector<MvsecRow>& right);
// Rows of an EventChunk (t_us -> seconds as t_us / 1e6, polarity -1/+1).
[[nodiscard]] std::vector<MvsecRow> mvsec_rows(const EventChunk& events);

// MVSEC <seq>_gt.hdf5: davis/left/pose float64 (N, 4, 4) T_world_cam and davis/left/pose_ts (N,) seconds.
void write_mvsec_gt(const std::filesystem::path& path, const std::vector<double>& t_s, const std::vector<Mat4>& poses);

struct DsecLayout {
  std::int64_t t_offset_us = 0;
  hsize_t chunk_rows = 16384;
  bool blosc = true;  // falls back to plain chunks when blosc_available() is false and `require` unset
  bool write_ms_to_idx = true;
  bool write_t_offset = true;
};
// DSEC events.h5: events/x uint16, events/y uint16, events/t uint32 (t_us - t_offset), events/p uint8
// (0/1), t_offset int64 scalar, ms_to_idx uint64 (first index with t >= ms * 1000), Blosc-zstd.
void write_dsec_events(const std::filesystem::path& path, const EventChunk& events, const DsecLayout& layout = {});

// DSEC rectify_map.h5: rectify_map float32 (H, W, 2).
void write_dsec_rectify_map(const std::filesystem::path& path, SensorSize size, const std::vector<float>& map_x,
                            const std::vector<float>& map_y);

}  // namespace esvo::test::h5
