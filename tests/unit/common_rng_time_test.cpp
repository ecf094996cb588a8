// common: the seeded generator (reproducible, substreams independent, unbiased ranges) and µs time helpers.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/common/time.hpp"
#include "esvo/common/types.hpp"

namespace esvo {
namespace {

TEST(Rng, SameSeedSameSequence) {
  Rng a(7), b(7), c(8);
  bool any_diff = false;
  for (int i = 0; i < 100; ++i) {
    const auto va = a.next_u64();
    EXPECT_EQ(va, b.next_u64());
    any_diff |= va != c.next_u64();
  }
  EXPECT_TRUE(any_diff);
}

TEST(Rng, KnownFirstValueIsPlatformIndependent) {
  // SplitMix64 reference value for seed 0 (first output): 0xe220a8397b1dcdaf.
  Rng r(0);
  EXPECT_EQ(r.next_u64(), 0xe220a8397b1dcdafULL);
}

TEST(Rng, DerivedStreamsDifferByNameAndIndex) {
  std::set<std::uint64_t> firsts;
  for (const char* name : {"ransac", "sim.scene", "sim.events"}) {
    for (std::uint64_t i = 0; i < 10; ++i) firsts.insert(Rng::derive(1, name, i).next_u64());
  }
  EXPECT_EQ(firsts.size(), 30U);
  EXPECT_EQ(Rng::derive(5, "x", 3).next_u64(), Rng::derive(5, "x", 3).next_u64());
}

TEST(Rng, UniformIndexCoversRangeWithoutBias) {
  Rng r(3);
  std::vector<int> counts(7, 0);
  constexpr int kDraws = 70000;
  for (int i = 0; i < kDraws; ++i) {
    const auto k = r.uniform_index(7);
    ASSERT_LT(k, 7U);
    ++counts[k];
  }
  for (int c : counts) EXPECT_NEAR(c, kDraws / 7, 400);  // ~5 sigma
  EXPECT_EQ(r.uniform_index(0), 0U);
}

TEST(Rng, Uniform01AndNormalMoments) {
  Rng r(11);
  double sum = 0, sum_sq = 0, nsum = 0, nsum_sq = 0;
  constexpr int kN = 100000;
  for (int i = 0; i < kN; ++i) {
    const double u = r.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    sum += u;
    sum_sq += u * u;
    const double n = r.normal();
    nsum += n;
    nsum_sq += n * n;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.01);
  EXPECT_NEAR(sum_sq / kN - 0.25, 1.0 / 12.0, 0.01);
  EXPECT_NEAR(nsum / kN, 0.0, 0.02);
  EXPECT_NEAR(nsum_sq / kN, 1.0, 0.02);
}

TEST(Time, FormatsFromIntegers) {
  EXPECT_EQ(format_us_as_seconds(0), "0.000000");
  EXPECT_EQ(format_us_as_seconds(1504645177500123), "1504645177.500123");
  EXPECT_EQ(format_us_as_seconds(-1), "-0.000001");
  EXPECT_EQ(format_us_as_seconds(-1500000), "-1.500000");
  EXPECT_EQ(format_us_as_seconds(std::numeric_limits<std::int64_t>::min()), "-9223372036854.775808");
}

TEST(Time, SecondsToMicroseconds) {
  EXPECT_EQ(seconds_to_us(1504645177.5), 1504645177500000);
  EXPECT_EQ(seconds_to_us(-0.0000014), -1);
  EXPECT_THROW((void)seconds_to_us(std::nan("")), DataError);
  EXPECT_THROW((void)seconds_to_us(1e20), DataError);
}

TEST(Time, ParsesSecondsExactlyToNanoseconds) {
  EXPECT_EQ(parse_seconds_to_ns("1504645177.500123456"), 1504645177500123456);
  EXPECT_EQ(parse_seconds_to_ns("36470.775"), 36470775000000);
  EXPECT_EQ(parse_seconds_to_ns("-0.5"), -500000000);
  EXPECT_EQ(parse_seconds_to_ns("12"), 12000000000);
  EXPECT_EQ(parse_seconds_to_ns("0.0000000015"), 2);  // rounded at the 10th decimal
  EXPECT_EQ(parse_seconds_to_ns("1.5e3"), 1500000000000);
  EXPECT_FALSE(parse_seconds_to_ns("abc"));
  EXPECT_FALSE(parse_seconds_to_ns("1.2.3"));
  EXPECT_FALSE(parse_seconds_to_ns(""));
}

TEST(Types, HalfOpenWindow) {
  const TimeWindow w{10, 20};
  EXPECT_TRUE(w.contains(10));
  EXPECT_FALSE(w.contains(20));
  EXPECT_EQ(w.duration_us(), 10);
  EXPECT_TRUE((TimeWindow{5, 5}).empty());
}

}  // namespace
}  // namespace esvo
