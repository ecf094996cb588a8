// Lucas-Kanade sub-pixel refinement of a descriptor on a smooth block: recovers a known fractional shift.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "esvo/frontend/matching.hpp"
#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend {
namespace {

// A smooth 2D pattern (blurred corner-like bump) sampled on the integer grid, shifted by (sx, sy).
double pattern(double x, double y) {
  return std::exp(-0.15 * ((x - 0.3) * (x - 0.3) + 0.6 * (y + 0.2) * (y + 0.2))) + 0.2 * std::tanh(0.8 * (x + y));
}

struct Block {
  int cols = 15, rows = 15;
  std::vector<float> v;
  // Block pixel (q, r) holds pattern(q - c - sx, r - c - sy), c the centre.
  Block(double sx, double sy) : v(static_cast<std::size_t>(cols * rows)) {
    const int c = cols / 2;
    for (int r = 0; r < rows; ++r) {
      for (int q = 0; q < cols; ++q)
        v[static_cast<std::size_t>(r * cols + q)] = static_cast<float>(pattern(q - c - sx, r - c - sy));
    }
  }
};

Descriptor template_desc() {
  float w[kPatchSize];
  for (int r = 0; r < kPatchSide; ++r) {
    for (int q = 0; q < kPatchSide; ++q) w[r * kPatchSide + q] = static_cast<float>(pattern(q - 2, r - 2));
  }
  Descriptor d{};
  EXPECT_TRUE(normalize_patch(w, kPatchSize, d.data()));
  return d;
}

// Shifts up to 0.6 px: the refinement starts at the best integer position.
TEST(RefineLk, RecoversFractionalShifts2D) {
  const Descriptor d = template_desc();
  for (const double sx : {-0.6, -0.4, -0.1, 0.0, 0.25, 0.5, 0.6}) {
    for (const double sy : {-0.45, 0.0, 0.35}) {
      const Block b(sx, sy);
      // The template's window in the block starts at the centre - 2 (shift 0).
      Vec2 shift;
      ASSERT_TRUE(refine_lk(d, b.v.data(), b.cols, b.rows, b.cols / 2 - 2, b.rows / 2 - 2, true, &shift))
          << sx << " " << sy;
      EXPECT_NEAR(shift.x(), sx, 0.05) << sx << " " << sy;
      EXPECT_NEAR(shift.y(), sy, 0.05) << sx << " " << sy;
    }
  }
}

TEST(RefineLk, OneDimensionalKeepsTheRow) {
  const Descriptor d = template_desc();
  const Block b(0.4, 0.0);
  Vec2 shift;
  ASSERT_TRUE(refine_lk(d, b.v.data(), b.cols, b.rows, b.cols / 2 - 2, b.rows / 2 - 2, false, &shift));
  EXPECT_NEAR(shift.x(), 0.4, 0.05);
  EXPECT_EQ(shift.y(), 0.0);
}

TEST(RefineLk, RefusesWindowsAtTheBlockEdge) {
  const Descriptor d = template_desc();
  const Block b(0.0, 0.0);
  Vec2 shift;
  EXPECT_FALSE(refine_lk(d, b.v.data(), b.cols, b.rows, 1, b.rows / 2 - 2, true, &shift));
  EXPECT_FALSE(refine_lk(d, b.v.data(), b.cols, b.rows, b.cols - kPatchSide - 1, b.rows / 2 - 2, true, &shift));
}

TEST(RefineLkRaw, RecoversShiftsOfAnExponentialTrail) {
  // A time-surface trail: tau = exp(x / 3) (times a profile across it). A gain absorbs any shift of
  // it along x; the raw fit (no gain) still recovers the shift.
  const auto trail = [](double x, double y) { return std::exp(x / 3.0 - 2.0) * (1.0 + 0.3 * std::tanh(y)); };
  for (const double sx : {-0.6, -0.2, 0.3, 0.55}) {
    for (const double sy : {-0.4, 0.0, 0.3}) {
      std::vector<float> block(15 * 15);
      for (int r = 0; r < 15; ++r) {
        for (int q = 0; q < 15; ++q)
          block[static_cast<std::size_t>(r * 15 + q)] = static_cast<float>(trail(q - 7 - sx, r - 7 - sy));
      }
      RawPatch raw{};
      for (int r = 0; r < kPatchSide; ++r) {
        for (int q = 0; q < kPatchSide; ++q)
          raw[static_cast<std::size_t>(r * kPatchSide + q)] = static_cast<float>(trail(q - 2, r - 2));
      }
      Vec2 shift;
      ASSERT_TRUE(refine_lk_raw(raw, block.data(), 15, 15, 5, 5, &shift)) << sx << " " << sy;
      EXPECT_NEAR(shift.x(), sx, 0.05) << sx << " " << sy;
      EXPECT_NEAR(shift.y(), sy, 0.05) << sx << " " << sy;
    }
  }
}

TEST(RefineLk, FlatBlockFails) {
  const Descriptor d = template_desc();
  std::vector<float> flat(15 * 15, 0.5F);
  Vec2 shift;
  EXPECT_FALSE(refine_lk(d, flat.data(), 15, 15, 5, 5, true, &shift));
}

}  // namespace
}  // namespace esvo::frontend
