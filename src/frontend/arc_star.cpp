#include "esvo/frontend/arc_star.hpp"

#include <algorithm>
#include <string>

#include "esvo/common/check.hpp"
#include "esvo/common/error.hpp"
#include "esvo/common/isa.hpp"

namespace esvo::frontend {

// ---------------------------------------------------------------------------------------------------

ArcStarDetector::ArcStarDetector(SensorSize sensor, std::int64_t filter_ticks)
    : sensor_(sensor), width_(sensor.width_px), height_(sensor.height_px), filter_ticks_(filter_ticks) {
  ESVO_CHECK(sensor.width_px > 0 && sensor.height_px > 0) << "sensor " << sensor.width_px << "x" << sensor.height_px;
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

// The per-event loop of process_range(): process() on each event.
std::size_t ArcStarDetector::detect_block_scalar(const EventChunk& chunk, std::size_t begin, std::size_t end,
                                                 std::size_t prefetch_end, std::size_t* corners, std::size_t* done) {
  const std::int64_t* ts = chunk.t_us.data();
  const std::uint16_t* xs = chunk.x.data();
  const std::uint16_t* ys = chunk.y.data();
  const std::int8_t* ps = chunk.polarity.data();
  std::size_t n = 0;
  for (std::size_t i = begin; i < end; ++i) {
    if (i + kPrefetchDistance < prefetch_end) {
      const std::size_t a = i + kPrefetchDistance;
      prefetch(xs[a], ys[a], ps[a] > 0);
    }
    if (xs[i] >= width_ || ys[i] >= height_) {
      *done = i;
      return n;
    }
    if (process(ts[i], xs[i], ys[i], ps[i] > 0)) corners[n++] = i;
  }
  *done = end;
  return n;
}

std::size_t ArcStarDetector::filter_range(const EventChunk& chunk, std::size_t begin, std::size_t end,
                                          std::array<std::vector<std::uint32_t>, 2>* passed) {
  ESVO_DCHECK(begin <= end && end <= chunk.size() && end <= 0xffffffffU);
  const std::int64_t* ts = chunk.t_us.data();
  const std::uint16_t* xs = chunk.x.data();
  const std::uint16_t* ys = chunk.y.data();
  const std::int8_t* ps = chunk.polarity.data();
  for (std::size_t i = begin; i < end; ++i) {
    if (i + kUpdatePrefetchDistance < end) {
      const std::size_t a = i + kUpdatePrefetchDistance;
      if (xs[a] < width_ && ys[a] < height_) prefetch_line(&t_last_[2 * flat(xs[a], ys[a])]);
    }
    if (xs[i] >= width_ || ys[i] >= height_) return i;
    // update() without its t_ref write (detect_passed() makes it, in the same order per polarity).
    const int p = ps[i] > 0 ? 1 : 0;
    if (update_last(ts[i], flat(xs[i], ys[i]), p)) {
      (*passed)[static_cast<std::size_t>(p)].push_back(static_cast<std::uint32_t>(i));
    }
  }
  return end;
}

void ArcStarDetector::detect_passed(const EventChunk& chunk, int polarity, const std::vector<std::uint32_t>& passed,
                                    std::vector<std::uint32_t>* corners) {
  if (active_isa() == Isa::Avx512) {
    detect_passed_avx512(chunk, polarity, passed, corners);
  } else {
    detect_passed_scalar(chunk, polarity, passed, corners);
  }
}

void ArcStarDetector::detect_passed_scalar(const EventChunk& chunk, int polarity,
                                           const std::vector<std::uint32_t>& passed,
                                           std::vector<std::uint32_t>* corners) {
  std::int64_t* refs = t_ref_[static_cast<std::size_t>(polarity)].data();
  for (std::size_t k = 0; k < passed.size(); ++k) {
    if (k + kPrefetchDistance < passed.size()) {
      const std::uint32_t a = passed[k + kPrefetchDistance];
      prefetch(chunk.x[a], chunk.y[a], polarity == 1);
    }
    const std::uint32_t i = passed[k];
    const int x = chunk.x[i];
    const int y = chunk.y[i];
    std::int64_t* ref = refs + flat(x, y);
    *ref = chunk.t_us[i];
    if (!near_border(x, y) && corner_test(ref)) corners->push_back(i);
  }
}

std::size_t ArcStarDetector::detect_block(const EventChunk& chunk, std::size_t begin, std::size_t end,
                                          std::size_t prefetch_end, std::size_t* corners, std::size_t* done) {
  ESVO_DCHECK(begin <= end && end <= prefetch_end && prefetch_end <= chunk.size());
  return active_isa() == Isa::Avx512 ? detect_block_avx512(chunk, begin, end, prefetch_end, corners, done)
                                     : detect_block_scalar(chunk, begin, end, prefetch_end, corners, done);
}

}  // namespace esvo::frontend
