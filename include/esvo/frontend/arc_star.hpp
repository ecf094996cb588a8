#pragma once
// Event maps of one camera (the "SAE" of Arc*) and the Arc* corner detector (Alzugaray & Chli 2018),
// with the rules of the reference implementation as README "Arc* corner detector" states them.
//
// Timestamps are unit-agnostic int64 ticks: the filter constant kappa is given in the same unit
// (µs in the core; the `corners` command on ECD text uses exact ns, so that the results match the
// reference that compares double seconds). Events must be fed in non-decreasing time order.
//
// State: per polarity p, t_last[p] (every event) and t_ref[p] (only events that pass the filter),
// flat int64 arrays sized from the sensor, initialised to kLongAgo (far in the past, yet t - kLongAgo
// and kLongAgo + kappa cannot overflow for any |t| < 2^61).
//
// Memory layout: t_last is interleaved by polarity ([2 * pixel + p]) so that the filter reads one
// cache line; t_ref is one array per polarity so that a circle reads only its own polarity.
// The circles are precomputed as flat-index deltas; the per-event work allocates nothing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/frontend/arc_length.hpp"

namespace esvo::frontend {

inline constexpr std::int64_t kLongAgo = std::numeric_limits<std::int64_t>::min() / 4;
inline constexpr int kArcStarBorderPx = 4;

class ArcStarDetector {
 public:
  // `filter_ticks` = kappa in the unit of the timestamps fed to process(). Throws ConfigError-free
  // esvo::Error if the sensor is smaller than 1x1 or kappa is negative (caller contract).
  ArcStarDetector(SensorSize sensor, std::int64_t filter_ticks);
  // An empty detector (no sensor) to assign a real one to.
  ArcStarDetector() = default;

  // Updates the maps with event (t, x, y, polarity: true = positive) and returns whether Arc* flags
  // it as a corner. Throws DataError if (x, y) lies outside the sensor (checked before any access).
  bool process(std::int64_t t, int x, int y, bool positive) {
    if (static_cast<unsigned>(x) >= static_cast<unsigned>(width_) ||
        static_cast<unsigned>(y) >= static_cast<unsigned>(height_)) {
      throw_out_of_range(x, y);
    }
    // Filter (in update()): only the first event of a burst (or after a polarity change) reaches t_ref.
    if (!update(t, x, y, positive)) return false;
    if (near_border(x, y)) return false;
    return corner_test(t_ref_[positive ? 1 : 0].data() + flat(x, y));
  }

  // The corner test of process() on the circles around `ref` (the event's t_ref entry, already written;
  // at least kArcStarBorderPx from the border).
  [[nodiscard]] bool corner_test(const std::int64_t* ref) const {
    std::array<std::int64_t, 2 * kLargeCircleSize> w;
    for (std::size_t i = 0; i < kSmallCircleSize; ++i) {
      const std::int64_t value = ref[small_delta_[i]];
      w[i] = value;
      w[i + kSmallCircleSize] = value;
    }
    if (!arc_length_passes(arc_length_doubled<kSmallCircleSize, 3>(w.data()), kSmallCircleSize, 3, 6)) return false;
    for (std::size_t i = 0; i < kLargeCircleSize; ++i) {
      const std::int64_t value = ref[large_delta_[i]];
      w[i] = value;
      w[i + kLargeCircleSize] = value;
    }
    return arc_length_passes(arc_length_doubled<kLargeCircleSize, 4>(w.data()), kLargeCircleSize, 4, 8);
  }

  // Processes events [begin, end) of `chunk` in order and calls on_corner(i) for every corner, in
  // order. Same result as process() on each event; faster: the map lines of the event
  // `kPrefetchDistance` ahead are prefetched (the maps are much larger than the caches), and at
  // Isa::Avx512 the arc lengths come from a branch-free vector kernel (kernels/; exactly the
  // same sizes as arc_length_doubled(), tested). Events are processed in blocks of kCornerBlock;
  // on_corner is called after each block, before the next one is processed.
  template <class OnCorner>
  void process_range(const EventChunk& chunk, std::size_t begin, std::size_t end, OnCorner&& on_corner) {
    std::array<std::size_t, kCornerBlock> corners;
    while (begin < end) {
      const std::size_t stop = end - begin > kCornerBlock ? begin + kCornerBlock : end;
      std::size_t done = stop;
      const std::size_t n = detect_block(chunk, begin, stop, end, corners.data(), &done);
      for (std::size_t k = 0; k < n; ++k) on_corner(corners[k]);
      if (done != stop) throw_out_of_range(chunk.x[done], chunk.y[done]);
      begin = stop;
    }
  }
  static constexpr std::size_t kCornerBlock = 512;

  // process_range() in two phases, so that two threads can share one camera's Arc*:
  // filter_range() makes the t_last updates and the filter decisions of events [begin, end) in order
  // and appends the indices of the events that pass it to passed[polarity] (t_ref untouched); it
  // stops before the first event outside the sensor and returns its index (else end).
  // detect_passed(p, ...) then writes t_ref[p] and runs the corner test for passed[p], in order, and
  // appends the corners' indices to `corners`. t_ref[p] is written and read by the events of polarity
  // p only, so detect_passed(0) and detect_passed(1) may run at once (nothing else may touch the
  // detector meanwhile). Afterwards the maps are those of process_range() on [begin, returned index),
  // and its corners are the two lists merged in index order. Indices must fit 32 bits.
  std::size_t filter_range(const EventChunk& chunk, std::size_t begin, std::size_t end,
                           std::array<std::vector<std::uint32_t>, 2>* passed);
  void detect_passed(const EventChunk& chunk, int polarity, const std::vector<std::uint32_t>& passed,
                     std::vector<std::uint32_t>* corners);
  // The DataError of process() for an event at (x, y) outside the sensor.
  [[noreturn]] void throw_out_of_range(int x, int y) const;
  static constexpr std::size_t kPrefetchDistance = 8;
  static constexpr std::size_t kUpdatePrefetchDistance = 32;

  // The map updates of process() without the corner test (process() starts with it; also for a
  // camera whose corners nobody uses): t_last, and t_ref through the filter. Returns whether the
  // event passed the filter (t_ref written). Same DataError for an event outside the sensor.
  // Without a branch on the filter (whether an event passes it is as unpredictable as a coin; the
  // Arc* path branches on the result anyway, update_range() does not): t_ref is rewritten with
  // either t or its own value.
  bool update(std::int64_t t, int x, int y, bool positive) {
    if (static_cast<unsigned>(x) >= static_cast<unsigned>(width_) ||
        static_cast<unsigned>(y) >= static_cast<unsigned>(height_)) {
      throw_out_of_range(x, y);
    }
    const std::size_t pixel = flat(x, y);
    const int p = positive ? 1 : 0;
    const bool pass = update_last(t, pixel, p);
    std::int64_t* ref = &t_ref_[static_cast<std::size_t>(p)][pixel];
    // A mask select (GCC turns `pass ? t : *ref` back into the branch).
    const std::int64_t keep = static_cast<std::int64_t>(pass) - 1;
    *ref = (t & ~keep) | (*ref & keep);
    return pass;
  }
  // The t_last half of update() (at flat pixel index `pixel`, polarity p = 0 / 1): returns the filter's
  // decision, whether the event reaches t_ref (written by the caller).
  bool update_last(std::int64_t t, std::size_t pixel, int p) {
    ++generation_;
    std::int64_t* last = &t_last_[2 * pixel];
    const std::int64_t mine = last[p];
    const std::int64_t other = last[1 - p];
    last[p] = t;
    return (t > mine + filter_ticks_) | (other > mine);
  }
  // update() on events [begin, end) of `chunk` in order (the map lines prefetched ahead, as in
  // process_range()).
  void update_range(const EventChunk& chunk, std::size_t begin, std::size_t end) {
    const std::int64_t* t = chunk.t_us.data();
    const std::uint16_t* xs = chunk.x.data();
    const std::uint16_t* ys = chunk.y.data();
    const std::int8_t* ps = chunk.polarity.data();
    for (std::size_t i = begin; i < end; ++i) {
      if (i + kUpdatePrefetchDistance < end) {
        const std::size_t a = i + kUpdatePrefetchDistance;
        if (xs[a] < width_ && ys[a] < height_) {
          const std::size_t pixel = flat(xs[a], ys[a]);
          prefetch_line(&t_last_[2 * pixel]);
          prefetch_line(&t_ref_[ps[a] > 0 ? 1 : 0][pixel]);
        }
      }
      update(t[i], xs[i], ys[i], ps[i] > 0);
    }
  }

  [[nodiscard]] const SensorSize& sensor() const noexcept { return sensor_; }
  [[nodiscard]] std::int64_t filter_ticks() const noexcept { return filter_ticks_; }
  // Latest event time of either polarity at flat pixel index y * W + x (kLongAgo if none).
  [[nodiscard]] std::int64_t t_latest(std::size_t pixel) const noexcept {
    const std::int64_t a = t_last_[2 * pixel];
    const std::int64_t b = t_last_[2 * pixel + 1];
    return a > b ? a : b;
  }
  // The t_last map itself ([2 * pixel + polarity], 2 * width * height values): bulk readers.
  [[nodiscard]] const std::int64_t* t_last_data() const noexcept { return t_last_.data(); }
  // Prefetches the map line t_latest(pixel) reads.
  void prefetch_latest(std::size_t pixel) const noexcept { prefetch_line(&t_last_[2 * pixel]); }
  [[nodiscard]] std::int64_t t_last(int x, int y, bool positive) const noexcept {
    return t_last_[2 * flat(x, y) + (positive ? 1 : 0)];
  }
  [[nodiscard]] std::int64_t t_ref(int x, int y, bool positive) const noexcept {
    return t_ref_[positive ? 1 : 0][flat(x, y)];
  }
  // Changes whenever the maps change (every processed event, reset): caches key on it.
  [[nodiscard]] std::uint64_t generation() const noexcept { return generation_; }
  // Back to the initial state (every map "long ago").
  void reset();

 private:
  // process_range() on [begin, end): writes the indices of the corners to `corners` (room for
  // end - begin) and returns their count; stops before the first event outside the sensor (*done =
  // its index, else end) without touching the maps for it. Events before prefetch_end (>= end) are
  // prefetched ahead.
  std::size_t detect_block(const EventChunk& chunk, std::size_t begin, std::size_t end, std::size_t prefetch_end,
                           std::size_t* corners, std::size_t* done);
  std::size_t detect_block_scalar(const EventChunk& chunk, std::size_t begin, std::size_t end, std::size_t prefetch_end,
                                  std::size_t* corners, std::size_t* done);
  std::size_t detect_block_avx512(const EventChunk& chunk, std::size_t begin, std::size_t end, std::size_t prefetch_end,
                                  std::size_t* corners, std::size_t* done);
  void detect_passed_scalar(const EventChunk& chunk, int polarity, const std::vector<std::uint32_t>& passed,
                            std::vector<std::uint32_t>* corners);
  void detect_passed_avx512(const EventChunk& chunk, int polarity, const std::vector<std::uint32_t>& passed,
                            std::vector<std::uint32_t>* corners);
  // The border test of step 2.
  [[nodiscard]] bool near_border(int x, int y) const noexcept {
    return x < kArcStarBorderPx || x >= width_ - kArcStarBorderPx || y < kArcStarBorderPx ||
           y >= height_ - kArcStarBorderPx;
  }
  // One cache line into all cache levels. An asm statement, because GCC 12 at -O2/-O3 dropped every
  // __builtin_prefetch of prefetch() below as dead code (none was left in the binary).
  static void prefetch_line(const void* p) noexcept {
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    asm volatile("prefetcht0 %0" : : "m"(*static_cast<const char*>(p)));
#else
    __builtin_prefetch(p, 0, 3);
#endif
  }
  void prefetch(int x, int y, bool positive) const noexcept {
    if (x >= width_ || y >= height_) return;  // process() will throw on it
    const std::size_t pixel = flat(x, y);
    prefetch_line(&t_last_[2 * pixel]);
    if (x < kArcStarBorderPx || x >= width_ - kArcStarBorderPx || y < kArcStarBorderPx ||
        y >= height_ - kArcStarBorderPx) {
      return;
    }
    const std::int64_t* ref = t_ref_[positive ? 1 : 0].data() + pixel - kArcStarBorderPx;
    for (int dy = -kArcStarBorderPx; dy <= kArcStarBorderPx; ++dy) {
      const std::int64_t* row = ref + static_cast<std::ptrdiff_t>(dy) * width_;
      prefetch_line(row);
      prefetch_line(row + 2 * kArcStarBorderPx);
    }
  }
  [[nodiscard]] std::size_t flat(int x, int y) const noexcept {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
  }

  SensorSize sensor_;
  int width_ = 0;
  int height_ = 0;
  std::int64_t filter_ticks_ = 0;
  std::uint64_t generation_ = 0;
  std::vector<std::int64_t> t_last_;                // [2 * pixel + polarity]
  std::array<std::vector<std::int64_t>, 2> t_ref_;  // [polarity][pixel]
  std::array<std::ptrdiff_t, kSmallCircleSize> small_delta_{};
  std::array<std::ptrdiff_t, kLargeCircleSize> large_delta_{};
};

namespace detail {
// The vector kernels behind process_range() at Isa::Avx512 (kernels/arc_star_avx512.cpp; tests compare
// them with arc_length_doubled()).
// The arc length on the small circle (16 values in circle order, m = 3) / the large circle (20 values
// in circle order, m = 4) of an event at time t. Returns -1 instead when the kernel cannot be exact:
// a value that is not kLongAgo and lies more than 2^31 - 2 ticks before t (or after it); the caller
// then uses arc_length_doubled().
// Only callable if isa_supported(Isa::Avx512).
[[nodiscard]] int arc_length_small_avx512(const std::int64_t* v, std::int64_t t) noexcept;
[[nodiscard]] int arc_length_large_avx512(const std::int64_t* w, std::int64_t t) noexcept;
// The same on 16 x int32 lanes (tried first): -1 also for a value that is not kLongAgo and lies more
// than 2^26 - 2 (small) / 2^25 - 2 (large) ticks before t (or after it); the caller then uses the above.
[[nodiscard]] int arc_length_small32_avx512(const std::int64_t* v, std::int64_t t) noexcept;
[[nodiscard]] int arc_length_large32_avx512(const std::int64_t* w, std::int64_t t) noexcept;
}  // namespace detail

}  // namespace esvo::frontend
