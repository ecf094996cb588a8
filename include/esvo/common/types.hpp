#pragma once
// Basic value types shared by every module.
//
// Time is int64 microseconds on one absolute time base everywhere in the core
// (MVSEC: llround(t_s * 1e6) of the Unix-time seconds; DSEC: t + t_offset). Never double seconds.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace esvo {

enum class CameraId : std::uint8_t { Left = 0, Right = 1 };

struct SensorSize {
  int width_px = 0;
  int height_px = 0;
  [[nodiscard]] bool contains(int x, int y) const noexcept { return x >= 0 && y >= 0 && x < width_px && y < height_px; }
  bool operator==(const SensorSize&) const = default;
};

// Half-open time interval [begin_us, end_us). An event with t_us == end_us belongs to the next window.
struct TimeWindow {
  std::int64_t begin_us = 0;
  std::int64_t end_us = 0;
  [[nodiscard]] bool contains(std::int64_t t_us) const noexcept { return t_us >= begin_us && t_us < end_us; }
  [[nodiscard]] std::int64_t duration_us() const noexcept { return end_us - begin_us; }
  [[nodiscard]] bool empty() const noexcept { return end_us <= begin_us; }
  bool operator==(const TimeWindow&) const = default;
};

// One event. Polarity is +1 (brighter) or -1 (darker), normalised at the reader boundary.
struct Event {
  std::int64_t t_us = 0;
  std::uint16_t x = 0;
  std::uint16_t y = 0;
  std::int8_t polarity = 1;
  bool operator==(const Event&) const = default;
};

// One camera's events as structure-of-arrays, sorted by t_us (non-decreasing; file order kept for
// equal timestamps). Buffers are reused chunk after chunk: clear() keeps the capacity.
struct EventChunk {
  std::vector<std::int64_t> t_us;
  std::vector<std::uint16_t> x;
  std::vector<std::uint16_t> y;
  std::vector<std::int8_t> polarity;

  [[nodiscard]] std::size_t size() const noexcept { return t_us.size(); }
  [[nodiscard]] bool empty() const noexcept { return t_us.empty(); }
  [[nodiscard]] Event operator[](std::size_t i) const noexcept { return {t_us[i], x[i], y[i], polarity[i]}; }
  void clear() noexcept {
    t_us.clear();
    x.clear();
    y.clear();
    polarity.clear();
  }
  void reserve(std::size_t n) {
    t_us.reserve(n);
    x.reserve(n);
    y.reserve(n);
    polarity.reserve(n);
  }
  void push_back(const Event& e) {
    t_us.push_back(e.t_us);
    x.push_back(e.x);
    y.push_back(e.y);
    polarity.push_back(e.polarity);
  }
  // Appends events [begin, end) of `other`.
  void append(const EventChunk& other, std::size_t begin, std::size_t end);
  bool operator==(const EventChunk&) const = default;
};

// The events of both cameras in one time window; left and right stay separate. Where one merged order
// is needed, it is (t_us, camera: left before right, index within the camera's file).
struct StereoEventChunk {
  TimeWindow window;
  EventChunk left;
  EventChunk right;
  [[nodiscard]] EventChunk& camera(CameraId id) noexcept { return id == CameraId::Left ? left : right; }
  [[nodiscard]] const EventChunk& camera(CameraId id) const noexcept { return id == CameraId::Left ? left : right; }
};

}  // namespace esvo
