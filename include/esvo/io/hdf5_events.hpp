#pragma once
// Streaming readers of the MVSEC and DSEC event files (StereoEventSource, see event_source.hpp).
//
// MVSEC `<seq>_data.hdf5`: davis/{left,right}/events, N x 4 float (float64 in the official files),
//   columns [x, y, t, p]; t in seconds (Unix time) -> t_us = llround(t * 1e6); p > 0 is positive
//   (works for the -1/+1 of the official files and for 0/1); x, y integer-valued pixels.
// DSEC `events/{left,right}/events.h5`: events/{x,y,t,p} 1-D integer arrays, t in µs relative to
//   the scalar t_offset (absent: 0) -> t_us = t + t_offset; ms_to_idx (optional) gives O(1) window
//   starts; the arrays are Blosc-zstd compressed (the filter is checked before reading).
//
// Reading: rows are read in blocks of `block_rows` (DSEC: rounded up to whole chunks) into buffers
// allocated once, converted and checked in one pass: x, y inside the sensor, finite values, and
// timestamps that do not decrease after conversion. A decreasing timestamp throws DataError naming the
// file, dataset and row (unsorted_policy = Error), or the event is dropped and counted in
// SourceCounters::dropped_unsorted (Drop: an event is kept iff its t is >= the last kept event's t).
// The file is sought once (binary search / ms_to_idx) to the start of the selection and then read
// sequentially, so the delivered events never depend on the window schedule.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

#include "esvo/common/types.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/input_config.hpp"

namespace esvo::io {

inline constexpr SensorSize kMvsecSensor{346, 260};
inline constexpr SensorSize kDsecSensor{640, 480};

struct MvsecEventsOptions {
  std::filesystem::path file;  // <seq>_data.hdf5
  SensorSize sensor = kMvsecSensor;
  UnsortedPolicy unsorted_policy = UnsortedPolicy::Error;
  std::optional<TimeWindow> selection;  // served span = events' span ∩ selection
  std::size_t block_rows = std::size_t{1} << 16;
  std::string description;  // info().description; default "mvsec:<file>"
};

struct DsecEventsOptions {
  std::filesystem::path left_file;   // events/left/events.h5
  std::filesystem::path right_file;  // events/right/events.h5
  SensorSize sensor = kDsecSensor;
  UnsortedPolicy unsorted_policy = UnsortedPolicy::Error;
  std::optional<TimeWindow> selection;
  std::size_t block_rows = std::size_t{1} << 16;  // rounded up to a multiple of the chunk length
  // HDF5 chunk cache per dataset; 0 = auto: 4 chunks (at least 1 MiB). Blocks are whole chunks, so each
  // chunk is decompressed once; the cache serves the seeks. Bigger values only cost memory.
  std::size_t chunk_cache_bytes = 0;
  std::string description;  // default "dsec:<dir>"
};

// Both throw IoError (missing file/dataset, wrong dtype/shape, missing Blosc plugin, corrupt file) and
// DataError (bad values: found while reading, or in the first/last rows at open). A selection that does
// not overlap the events gives an empty span (info().span.empty()).
[[nodiscard]] std::unique_ptr<StereoEventSource> open_mvsec_events(const MvsecEventsOptions& options);
[[nodiscard]] std::unique_ptr<StereoEventSource> open_dsec_events(const DsecEventsOptions& options);

}  // namespace esvo::io
