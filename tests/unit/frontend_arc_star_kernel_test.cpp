// The AVX-512 arc-length kernels behind ArcStarDetector::process_range() against the scalar walk
// (arc_length_doubled), value for value (skipped where AVX-512 cannot run), and process_range() at each
// level against its plain C++ twin and against process().
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/common/types.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "support/lanes_isa.hpp"

namespace esvo::frontend {
namespace {

constexpr std::int64_t kMaxExactAge = (std::int64_t{1} << 31) - 2;

// One random circle of n values at time t: values t - age with ages drawn from a few levels (many
// ties), a scale that makes them distinct or equal, some kLongAgo and, if `far`, some older than the
// exact age range.
void random_circle(Rng& rng, int n, std::int64_t t, bool far, std::int64_t* v) {
  const std::uint32_t levels = 1 + rng.uniform_index(12);
  const std::int64_t scale = rng.uniform_index(3) == 0 ? 1 : 1 + static_cast<std::int64_t>(rng.uniform_index(40'000));
  const bool long_ago = rng.uniform_index(5) == 0;
  for (int i = 0; i < n; ++i) {
    v[i] = t - static_cast<std::int64_t>(rng.uniform_index(levels)) * scale;
    if (long_ago && rng.uniform_index(3) == 0) v[i] = kLongAgo;
    if (far && rng.uniform_index(4) == 0) v[i] = t - kMaxExactAge - static_cast<std::int64_t>(rng.uniform_index(3));
  }
}

bool any_far(const std::int64_t* v, int n, std::int64_t t) {
  for (int i = 0; i < n; ++i) {
    if (v[i] != kLongAgo && t - v[i] > kMaxExactAge) return true;
  }
  return false;
}

TEST(ArcStarKernel, SmallCircleEqualsTheWalk) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  Rng rng(21);
  int exact = 0;
  for (int trial = 0; trial < 300'000; ++trial) {
    const std::int64_t t = static_cast<std::int64_t>(rng.uniform_index(1u << 30)) * 4 - (std::int64_t{1} << 31);
    std::array<std::int64_t, 2 * kSmallCircleSize> w{};
    random_circle(rng, kSmallCircleSize, t, trial % 50 == 0, w.data());
    for (int i = 0; i < kSmallCircleSize; ++i)
      w[static_cast<std::size_t>(i + kSmallCircleSize)] = w[static_cast<std::size_t>(i)];
    const int size = detail::arc_length_small_avx512(w.data(), t);
    if (any_far(w.data(), kSmallCircleSize, t)) {
      ASSERT_EQ(size, -1) << "trial " << trial;
      continue;
    }
    ASSERT_EQ(size, (arc_length_doubled<kSmallCircleSize, 3>(w.data()))) << "trial " << trial;
    ++exact;
  }
  EXPECT_GT(exact, 250'000);
}

TEST(ArcStarKernel, LargeCircleEqualsTheWalk) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  Rng rng(22);
  int exact = 0;
  for (int trial = 0; trial < 300'000; ++trial) {
    const std::int64_t t = static_cast<std::int64_t>(rng.uniform_index(1u << 30)) * 4 - (std::int64_t{1} << 31);
    std::array<std::int64_t, 48> w{};
    random_circle(rng, kLargeCircleSize, t, trial % 50 == 0, w.data());
    for (int i = 0; i < 28; ++i) w[static_cast<std::size_t>(i + kLargeCircleSize)] = w[static_cast<std::size_t>(i)];
    const int size = detail::arc_length_large_avx512(w.data(), t);
    if (any_far(w.data(), kLargeCircleSize, t)) {
      ASSERT_EQ(size, -1) << "trial " << trial;
      continue;
    }
    ASSERT_EQ(size, (arc_length_doubled<kLargeCircleSize, 4>(w.data()))) << "trial " << trial;
    ++exact;
  }
  EXPECT_GT(exact, 250'000);
}

// The int32 kernels: exact for ages up to 2^26 - 2 (small circle) / 2^25 - 2 (large circle).
constexpr std::int64_t kMaxExactAge32Small = (std::int64_t{1} << 26) - 2;
constexpr std::int64_t kMaxExactAge32Large = (std::int64_t{1} << 25) - 2;

// A random circle for the int32 kernels: like random_circle(), plus (if `far`) values just inside and
// just beyond max_exact, and (sometimes) ages spread over the whole exact range.
void random_circle32(Rng& rng, int n, std::int64_t t, bool far, std::int64_t max_exact, std::int64_t* v) {
  random_circle(rng, n, t, false, v);
  const bool spread = rng.uniform_index(4) == 0;
  for (int i = 0; i < n; ++i) {
    if (spread && rng.uniform_index(2) == 0) {
      v[i] = t - static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(max_exact + 1)));
    }
    if (far && rng.uniform_index(4) == 0) v[i] = t - max_exact - 1 + static_cast<std::int64_t>(rng.uniform_index(3));
  }
}

bool any_beyond(const std::int64_t* v, int n, std::int64_t t, std::int64_t max_exact) {
  for (int i = 0; i < n; ++i) {
    if (v[i] != kLongAgo && t - v[i] > max_exact) return true;
  }
  return false;
}

// 300 000 random circles of N pixels through an int32 kernel against the walk (R = its arc rule):
// -1 exactly where an age exceeds max_exact, the walk's size everywhere else.
template <int N, int R>
void expect_int32_kernel_equals_walk(std::uint64_t seed, std::int64_t max_exact,
                                     int (*kernel)(const std::int64_t*, std::int64_t) noexcept) {
  Rng rng(seed);
  int exact = 0;
  int beyond = 0;
  for (int trial = 0; trial < 300'000; ++trial) {
    const std::int64_t t = static_cast<std::int64_t>(rng.uniform_index(1u << 30)) * 4 - (std::int64_t{1} << 31);
    std::array<std::int64_t, 48> w{};  // the circle, doubled for the walk (and padded for the loads)
    random_circle32(rng, N, t, trial % 20 == 0, max_exact, w.data());
    for (int i = 0; i + N < 48; ++i) w[static_cast<std::size_t>(i + N)] = w[static_cast<std::size_t>(i)];
    const int size = kernel(w.data(), t);
    if (any_beyond(w.data(), N, t, max_exact)) {
      ASSERT_EQ(size, -1) << "trial " << trial;
      ++beyond;
      continue;
    }
    ASSERT_EQ(size, (arc_length_doubled<N, R>(w.data()))) << "trial " << trial;
    ++exact;
  }
  EXPECT_GT(exact, 250'000);
  EXPECT_GT(beyond, 1'000);
}

TEST(ArcStarKernel, SmallCircleInt32EqualsTheWalk) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  expect_int32_kernel_equals_walk<kSmallCircleSize, 3>(23, kMaxExactAge32Small, detail::arc_length_small32_avx512);
}

TEST(ArcStarKernel, LargeCircleInt32EqualsTheWalk) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  expect_int32_kernel_equals_walk<kLargeCircleSize, 4>(24, kMaxExactAge32Large, detail::arc_length_large32_avx512);
}

TEST(ArcStarKernel, EdgesOfTheInt32AgeRange) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  const std::int64_t t = 5'000'000'000;
  std::array<std::int64_t, 48> w{};
  // All values at the oldest exact age (or one older, or kLongAgo), two / three newer ones. Also with
  // the newer ones at the oldest age minus one (ties just below the clamp) and at t + max (newest).
  for (const std::int64_t max_exact : {kMaxExactAge32Small, kMaxExactAge32Large}) {
    for (const std::int64_t oldest : {t - max_exact, t - max_exact - 1, kLongAgo}) {
      for (const std::int64_t newer : {t - 7, t - max_exact + 1, t + max_exact}) {
        const bool small_circle = max_exact == kMaxExactAge32Small;
        const bool exact = oldest != t - max_exact - 1;
        w.fill(oldest);
        if (small_circle) {
          w[3] = w[3 + kSmallCircleSize] = newer;
          w[4] = w[4 + kSmallCircleSize] = newer;
          const int size = detail::arc_length_small32_avx512(w.data(), t);
          EXPECT_EQ(size, exact ? (arc_length_doubled<kSmallCircleSize, 3>(w.data())) : -1) << oldest << " " << newer;
          // The int64 kernel decides wherever the int32 one cannot.
          EXPECT_EQ(detail::arc_length_small_avx512(w.data(), t), (arc_length_doubled<kSmallCircleSize, 3>(w.data())));
        } else {
          for (int i : {5, 6, 7, 18})
            w[static_cast<std::size_t>(i)] = w[static_cast<std::size_t>(i + kLargeCircleSize)] = newer;
          const int size = detail::arc_length_large32_avx512(w.data(), t);
          EXPECT_EQ(size, exact ? (arc_length_doubled<kLargeCircleSize, 4>(w.data())) : -1) << oldest << " " << newer;
          EXPECT_EQ(detail::arc_length_large_avx512(w.data(), t), (arc_length_doubled<kLargeCircleSize, 4>(w.data())));
        }
      }
    }
  }
  // Newer than t beyond the range: not exact either.
  w.fill(t - 5);
  w[2] = w[2 + kSmallCircleSize] = t + kMaxExactAge32Small + 2;
  EXPECT_EQ(detail::arc_length_small32_avx512(w.data(), t), -1);
  w.fill(t - 5);
  w[17] = w[17 + kLargeCircleSize] = t + kMaxExactAge32Large + 2;
  EXPECT_EQ(detail::arc_length_large32_avx512(w.data(), t), -1);
}

TEST(ArcStarKernel, EdgesOfTheExactAgeRange) {
  if (!test::isa_runnable(Isa::Avx512))
    GTEST_SKIP() << "avx512: not run here (the CPU lacks it or ESVO_ISA caps below it)";
  const std::int64_t t = 5'000'000'000;
  std::array<std::int64_t, 48> w{};
  // All values at the oldest exact age, one newer: exact. One step older: not exact. kLongAgo: exact.
  for (const std::int64_t oldest : {t - kMaxExactAge, t - kMaxExactAge - 1, kLongAgo}) {
    w.fill(oldest);
    w[3] = w[3 + kSmallCircleSize] = t - 7;
    w[4] = w[4 + kSmallCircleSize] = t - 7;
    const bool exact = oldest != t - kMaxExactAge - 1;
    const int small = detail::arc_length_small_avx512(w.data(), t);
    if (exact) {
      EXPECT_EQ(small, (arc_length_doubled<kSmallCircleSize, 3>(w.data())));
    } else {
      EXPECT_EQ(small, -1);
    }
    w.fill(oldest);
    for (int i : {5, 6, 7}) w[static_cast<std::size_t>(i)] = w[static_cast<std::size_t>(i + kLargeCircleSize)] = t;
    const int large = detail::arc_length_large_avx512(w.data(), t);
    if (exact) {
      EXPECT_EQ(large, (arc_length_doubled<kLargeCircleSize, 4>(w.data())));
    } else {
      EXPECT_EQ(large, -1);
    }
  }
  // Values newer than t (not produced by time-ordered events, still exact within the range).
  w.fill(t + 1000);
  w[9] = w[9 + kSmallCircleSize] = t + 5000;
  EXPECT_EQ(detail::arc_length_small_avx512(w.data(), t), (arc_length_doubled<kSmallCircleSize, 3>(w.data())));
}

// A random stream with edges sweeping over the sensor (so that corners occur) and noise.
EventChunk sweep_stream(SensorSize s, std::size_t n, std::int64_t dt_max, std::uint64_t seed) {
  Rng rng(seed);
  EventChunk c;
  std::int64_t t = 1'000'000;
  for (std::size_t i = 0; i < n; ++i) {
    t += static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(dt_max)));
    int x = 0;
    int y = 0;
    if (rng.uniform_index(3) == 0) {
      x = static_cast<int>(rng.uniform_index(static_cast<std::uint32_t>(s.width_px)));
      y = static_cast<int>(rng.uniform_index(static_cast<std::uint32_t>(s.height_px)));
    } else {  // a square's corner moving right and down
      const int offset = static_cast<int>((t / 2000) % 40);
      const int side = static_cast<int>(rng.uniform_index(20));
      if (rng.uniform_index(2) == 0) {
        x = 10 + offset + side;
        y = 10 + offset;
      } else {
        x = 10 + offset;
        y = 10 + offset + side;
      }
    }
    c.push_back({t, static_cast<std::uint16_t>(x % s.width_px), static_cast<std::uint16_t>(y % s.height_px),
                 static_cast<std::int8_t>(rng.uniform_index(4) == 0 ? -1 : 1)});
  }
  return c;
}

class ArcStarProcessRange : public test::IsaTest {};

void expect_same_corners(const EventChunk& chunk, SensorSize s, std::int64_t kappa) {
  // The test's level (test::IsaTest), and the plain C++ twin.
  ArcStarDetector vec(s, kappa), scalar(s, kappa);
  std::vector<std::size_t> a, b, c;
  vec.process_range(chunk, 0, chunk.size(), [&](std::size_t i) { a.push_back(i); });
  const Isa level = cap_isa(Isa::Scalar);
  scalar.process_range(chunk, 0, chunk.size(), [&](std::size_t i) { b.push_back(i); });
  cap_isa(level);
  ArcStarDetector single(s, kappa);
  for (std::size_t i = 0; i < chunk.size(); ++i) {
    if (single.process(chunk.t_us[i], chunk.x[i], chunk.y[i], chunk.polarity[i] > 0)) c.push_back(i);
  }
  EXPECT_GT(a.size(), 20u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a, c);
  EXPECT_EQ(vec.generation(), scalar.generation());
}

TEST_P(ArcStarProcessRange, GivesTheCornersOfProcess) {
  expect_same_corners(sweep_stream({64, 48}, 60'000, 30, 3), {64, 48}, 50'000);
  // Nanosecond ticks over ~ 10 s: many circle values beyond the exact age range (the walk decides).
  expect_same_corners(sweep_stream({64, 48}, 60'000, 300'000, 4), {64, 48}, 50'000'000);
  // Microsecond ticks over ~ 90 s: circle values beyond the int32 kernels' range (the int64 ones decide).
  expect_same_corners(sweep_stream({64, 48}, 60'000, 3'000, 6), {64, 48}, 50'000);
}

TEST_P(ArcStarProcessRange, OutOfRangeEventStopsAfterTheEarlierCorners) {
  const SensorSize s{64, 48};
  EventChunk chunk = sweep_stream(s, 5'000, 30, 5);
  const std::size_t bad = 3'000;
  chunk.x[bad] = 64;
  {
    ArcStarDetector d(s, 50'000);
    std::vector<std::size_t> corners;
    EXPECT_THROW(d.process_range(chunk, 0, chunk.size(), [&](std::size_t i) { corners.push_back(i); }), DataError);
    ArcStarDetector ref(s, 50'000);
    std::vector<std::size_t> expected;
    for (std::size_t i = 0; i < bad; ++i) {
      if (ref.process(chunk.t_us[i], chunk.x[i], chunk.y[i], chunk.polarity[i] > 0)) expected.push_back(i);
    }
    EXPECT_EQ(corners, expected);
    EXPECT_EQ(d.generation(), ref.generation());
  }
}

// filter_range() + detect_passed() per polarity (the two-thread split of process_range(), run here
// one after the other, negative polarity second so that an order dependence would show), merged in
// index order: the corners, the maps and the generation of process_range(); `bad`, if set, is an
// event outside the sensor, where both stop.
void expect_split_equals_process_range(const EventChunk& chunk, SensorSize s, std::int64_t kappa, std::size_t stop) {
  ArcStarDetector whole(s, kappa), split(s, kappa);
  std::vector<std::size_t> expected;
  if (stop == chunk.size()) {
    whole.process_range(chunk, 0, chunk.size(), [&](std::size_t i) { expected.push_back(i); });
  } else {
    EXPECT_THROW(whole.process_range(chunk, 0, chunk.size(), [&](std::size_t i) { expected.push_back(i); }), DataError);
  }
  std::array<std::vector<std::uint32_t>, 2> passed;
  EXPECT_EQ(split.filter_range(chunk, 0, chunk.size(), &passed), stop);
  std::array<std::vector<std::uint32_t>, 2> corners;
  split.detect_passed(chunk, 1, passed[1], &corners[1]);
  split.detect_passed(chunk, 0, passed[0], &corners[0]);
  std::vector<std::size_t> merged(corners[0].begin(), corners[0].end());
  merged.insert(merged.end(), corners[1].begin(), corners[1].end());
  std::sort(merged.begin(), merged.end());
  EXPECT_GT(expected.size(), 20u);
  EXPECT_EQ(merged, expected);
  EXPECT_EQ(split.generation(), whole.generation());
  for (int y = 0; y < s.height_px; ++y) {
    for (int x = 0; x < s.width_px; ++x) {
      for (const bool positive : {false, true}) {
        ASSERT_EQ(split.t_last(x, y, positive), whole.t_last(x, y, positive)) << x << "," << y;
        ASSERT_EQ(split.t_ref(x, y, positive), whole.t_ref(x, y, positive)) << x << "," << y;
      }
    }
  }
}

TEST_P(ArcStarProcessRange, PolaritySplitGivesTheCornersAndMapsOfProcessRange) {
  const SensorSize s{64, 48};
  for (const std::uint64_t seed : {7, 8}) {
    const EventChunk chunk = sweep_stream(s, 60'000, 30, seed);
    expect_split_equals_process_range(chunk, s, 50'000, chunk.size());
  }
  EventChunk chunk = sweep_stream(s, 20'000, 30, 9);
  chunk.y[12'345] = 48;
  expect_split_equals_process_range(chunk, s, 50'000, 12'345);
}

ESVO_INSTANTIATE_ISA_TESTS(ArcStarProcessRange);

}  // namespace
}  // namespace esvo::frontend
