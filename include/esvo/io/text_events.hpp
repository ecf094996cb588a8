#pragma once
// Plain-text events as the Event Camera Dataset writes them: one event a line, `t x y p`, with t in
// seconds (decimal), x and y integer raw pixels, p 0 (darker) or 1 (brighter). Blank lines and lines
// starting with '#' are skipped. A monocular source (issue 3 item 6).
//
// Timestamps are kept exactly: t_ns is the decimal text parsed into integer nanoseconds, and the
// number of decimals written in the file is kept per event, so that format_time(i) prints back the
// original text (for any input with at most 9 decimals and no exponent / leading '+' / leading zeros).

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/io/event_source.hpp"

namespace esvo::io {

struct TextEvents {
  std::vector<std::int64_t> t_ns;
  std::vector<std::uint16_t> x;
  std::vector<std::uint16_t> y;
  std::vector<std::int8_t> polarity;     // +1 / -1
  std::vector<std::uint8_t> t_decimals;  // decimals of the timestamp as written (0..9)
  SensorSize extent;                     // (max x + 1, max y + 1) over the events

  [[nodiscard]] std::size_t size() const noexcept { return t_ns.size(); }
  // The timestamp of event i as text, "as in the input".
  [[nodiscard]] std::string format_time(std::size_t i) const;
  // The events on the core's time base: t_us = round(t_ns / 1000), half away from zero.
  [[nodiscard]] EventChunk to_chunk_us() const;
};

// Reads `path`. If `sensor` is given, every x < width and y < height is checked. Throws IoError if
// the file cannot be read, DataError naming the file and line for a malformed line, a polarity other
// than 0/1, a negative or too large coordinate, or a decreasing timestamp.
[[nodiscard]] TextEvents read_text_events(const std::filesystem::path& path,
                                          std::optional<SensorSize> sensor = std::nullopt);

// A monocular StereoEventSource over a text file: the events are the left camera, the right camera is
// empty. `sensor` defaults to the extent of the events.
[[nodiscard]] std::unique_ptr<StereoEventSource> make_text_event_source(const std::filesystem::path& path,
                                                                        std::optional<SensorSize> sensor);

}  // namespace esvo::io
