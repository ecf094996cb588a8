// The noise estimate of frontend/event_activity.hpp on constructed event maps: uniform random noise of
// known density, a moving edge without noise, and the two together.
#include <gtest/gtest.h>

#include <cstdint>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/event_activity.hpp"

namespace esvo::frontend {
namespace {

constexpr int kW = 346;
constexpr int kH = 260;

// `count` noise events at uniformly random pixels and times in [t0, t1) (time order is not needed:
// only the latest event per pixel is read, and these tests never read the Arc* result).
void add_noise(ArcStarDetector& d, Rng& rng, int count, std::int64_t t0, std::int64_t t1) {
  for (int i = 0; i < count; ++i) {
    const auto t = t0 + static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(t1 - t0)));
    d.update(t, static_cast<int>(rng.uniform_index(kW)), static_cast<int>(rng.uniform_index(kH)),
             rng.uniform01() < 0.5);
  }
}

// A vertical edge sweeping from x0 to x1 over [t0, t1): every pixel of each column fires as it passes.
void add_edge(ArcStarDetector& d, int x0, int x1, std::int64_t t0, std::int64_t t1) {
  for (int x = x0; x < x1; ++x) {
    const std::int64_t t = t0 + (t1 - t0) * (x - x0) / (x1 - x0);
    for (int y = 0; y < kH; ++y) d.update(t, x, y, true);
  }
}

TEST(EventActivity, EstimatesUniformNoise) {
  // 1 %, 3 % and 6 % of the pixels (about 0.2, 0.6 and 1.2 Hz per pixel over 50 ms): within 5 %.
  for (const int count : {900, 2700, 5400}) {
    ArcStarDetector d({kW, kH}, 0);
    Rng rng(static_cast<std::uint64_t>(count));
    add_noise(d, rng, count, 1'000'000, 1'050'000);
    const PixelActivity a = pixel_activity(d, 1'000'000, 1'050'000);
    EXPECT_EQ(a.pixels, static_cast<std::uint32_t>(kW * kH));
    EXPECT_LE(a.active, static_cast<std::uint32_t>(count));  // a few pixels fire twice
    EXPECT_LT(a.isolated, a.active);
    EXPECT_NEAR(a.noise_pixels(), a.active, 0.05 * a.active) << count << " noise events";
  }
}

TEST(EventActivity, AnEdgeIsNotNoise) {
  ArcStarDetector d({kW, kH}, 0);
  add_edge(d, 100, 140, 1'000'000, 1'050'000);
  const PixelActivity a = pixel_activity(d, 1'000'000, 1'050'000);
  EXPECT_EQ(a.active, static_cast<std::uint32_t>(40 * kH));
  EXPECT_EQ(a.isolated, 0U);
  EXPECT_EQ(a.noise_pixels(), 0.0);
}

TEST(EventActivity, SeparatesNoiseFromAnEdge) {
  ArcStarDetector d({kW, kH}, 0);
  Rng rng(7);
  add_edge(d, 100, 140, 1'000'000, 1'050'000);
  add_noise(d, rng, 2000, 1'000'000, 1'050'000);
  const PixelActivity a = pixel_activity(d, 1'000'000, 1'050'000);
  // Noise on and next to the edge (12 % of the sensor) is not isolated, so the estimate errs low, on
  // the side that never takes the edge's 10 400 pixels for noise: 75-105 % of the 2 000 noise pixels.
  EXPECT_GT(a.noise_pixels(), 1500.0);
  EXPECT_LT(a.noise_pixels(), 2100.0);
}

TEST(EventActivity, OnlyTheWindowCounts) {
  ArcStarDetector d({kW, kH}, 0);
  Rng rng(3);
  add_noise(d, rng, 3000, 0, 50'000);  // before the window
  const PixelActivity before = pixel_activity(d, 50'000, 100'000);
  EXPECT_EQ(before.active, 0U);
  EXPECT_EQ(before.noise_pixels(), 0.0);
}

TEST(EventActivity, MoreIsolatedPixelsThanTheModelAllowsAreAllNoise) {
  // Every pixel of a checkerboard of period 2 in x and y: all isolated (each has no active
  // neighbour), 1/4 of the pixels — beyond what uniform noise can leave isolated (at most ~4.3 %).
  ArcStarDetector d({kW, kH}, 0);
  for (int y = 0; y < kH; y += 2) {
    for (int x = 0; x < kW; x += 2) d.update(10, x, y, true);
  }
  const PixelActivity a = pixel_activity(d, 0, 20);
  EXPECT_EQ(a.isolated, a.active);
  EXPECT_EQ(a.noise_pixels(), static_cast<double>(a.active));
}

}  // namespace
}  // namespace esvo::frontend
