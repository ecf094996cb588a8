#include "esvo/frontend/arc_star.hpp"

#include <algorithm>
#include <string>

#include "esvo/common/check.hpp"
#include "esvo/common/error.hpp"

namespace esvo::frontend {

ArcStarDetector::ArcStarDetector(SensorSize sensor, std::int64_t filter_ticks)
    : sensor_(sensor), width_(sensor.width_px), height_(sensor.height_px), filter_ticks_(filter_ticks) {
  ESVO_CHECK(sensor.width_px > 0 && sensor.height_px > 0)
      << "sensor " << sensor.width_px << "x" << sensor.height_px;
  ESVO_CHECK(filter_ticks >= 0) << "filter " << filter_ticks;
  ESVO_CHECK(filter_ticks < (std::int64_t{1} << 61)) << "filter " << filter_ticks;
  const std::size_t pixels = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  t_last_.assign(2 * pixels, kLongAgo);
  t_ref_[0].assign(pixels, kLongAgo);
  t_ref_[1].assign(pixels, kLongAgo);
  for (std::size_t i = 0; i < kSmallCircle.size(); ++i) {
    small_delta_[i] = static_cast<std::ptrdiff_t>(kSmallCircle[i][1]) * width_ + kSmallCircle[i][0];
  }
  for (std::size_t i = 0; i < kLargeCircle.size(); ++i) {
    large_delta_[i] = static_cast<std::ptrdiff_t>(kLargeCircle[i][1]) * width_ + kLargeCircle[i][0];
  }
}

void ArcStarDetector::reset() {
  ++generation_;
  std::fill(t_last_.begin(), t_last_.end(), kLongAgo);
  std::fill(t_ref_[0].begin(), t_ref_[0].end(), kLongAgo);
  std::fill(t_ref_[1].begin(), t_ref_[1].end(), kLongAgo);
}

void ArcStarDetector::throw_out_of_range(int x, int y) const {
  throw DataError("event at (x=" + std::to_string(x) + ", y=" + std::to_string(y) + ") lies outside the " +
                  std::to_string(width_) + "x" + std::to_string(height_) + " sensor (expected 0 <= x < " +
                  std::to_string(width_) + ", 0 <= y < " + std::to_string(height_) + ")");
}

}  // namespace esvo::frontend
