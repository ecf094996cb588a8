#pragma once
// The streaming stereo event source: a pull interface over half-open time windows.
//
// Contract:
//  * Times are absolute int64 µs (MVSEC: llround(t_s * 1e6); DSEC: t + t_offset).
//  * read(window, out) replaces `out` with every event whose t_us lies in [begin_us, end_us): an event
//    with t_us == end_us belongs to the next window. Windows must be requested in increasing,
//    non-overlapping order (checked: esvo::Error otherwise).
//  * Each camera's events keep file order (non-decreasing t; ties in file order). Left and right stay
//    separate; a merged order, where needed, is (t_us, left before right, file index).
//  * The events delivered do not depend on the window schedule: concatenating the chunks of any
//    schedule gives one full read. Memory is bounded by a few chunks, whatever the sequence length.
//  * read() returns false once window.begin_us >= info().span.end_us (nothing left).

#include <cstdint>
#include <memory>
#include <string>

#include "esvo/common/types.hpp"

namespace esvo::io {

struct SequenceInfo {
  SensorSize sensor;           // raw sensor size (both cameras)
  TimeWindow span;             // [first event, last event + 1) over both cameras, after selection
  std::uint64_t num_left = 0;  // events in span (when known; 0 if unknown)
  std::uint64_t num_right = 0;
  std::string description;  // e.g. "mvsec:/data/indoor_flying1"
};

// Counters the sources keep while reading (reported in metrics.json `counts`).
struct SourceCounters {
  std::uint64_t dropped_unsorted = 0;  // events dropped by unsorted_policy = drop
};

class StereoEventSource {
 public:
  virtual ~StereoEventSource() = default;
  [[nodiscard]] virtual const SequenceInfo& info() const noexcept = 0;
  virtual bool read(const TimeWindow& window, StereoEventChunk* out) = 0;
  [[nodiscard]] virtual SourceCounters counters() const noexcept { return {}; }
};

// In-memory source over already-loaded events (tests, simulator). Checks sortedness and bounds:
// throws DataError naming `info.description` otherwise.
[[nodiscard]] std::unique_ptr<StereoEventSource> make_memory_source(SequenceInfo info, EventChunk left,
                                                                    EventChunk right);

// Steps through `limit` in windows of chunk_us; the last window ends at limit.end_us.
class ChunkCursor {
 public:
  ChunkCursor(StereoEventSource& source, std::int64_t chunk_us, TimeWindow limit);
  // Fills `out` with the next window; false when the limit is exhausted.
  bool next(StereoEventChunk* out);
  [[nodiscard]] double fraction_done() const noexcept;

 private:
  StereoEventSource& source_;
  std::int64_t chunk_us_;
  TimeWindow limit_;
  std::int64_t next_begin_us_;
};

}  // namespace esvo::io
