// The per-frame memo of RectifiedTimeSurface (values(), windows()) and the dense matchers built on
// it: bit-for-bit the values of block(), the window sums of a block scan, and the first maximum of
// the ZNCC over every candidate window (the matchers skip work, never change a result).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <utility>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/matching.hpp"
#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend {
namespace {

RectificationLut identity_lut(SensorSize size) {
  const CameraModel cam(size, {200.0, 200.0, size.width_px / 2.0, size.height_px / 2.0}, DistortionModel::None, {});
  return RectificationLut(cam, SO3(), cam.intrinsics(), size);
}

// Mean and sum of squared deviations of the 5x5 window of `block` (cols wide) with top-left (q0, r0),
// in the old block scan's order: row sums of 5 in doubles from 0, then the 5 row sums.
struct WindowStats {
  double mean = 0.0, ss = 0.0;
};
WindowStats reference_window(const std::vector<float>& block, int cols, int q0, int r0) {
  double hs[kPatchSide], hq[kPatchSide];
  for (int k = 0; k < kPatchSide; ++k) {
    const float* row = block.data() + static_cast<std::ptrdiff_t>(r0 + k) * cols + q0;
    double a = 0.0, b = 0.0;
    for (int j = 0; j < kPatchSide; ++j) {
      a += row[j];
      b += static_cast<double>(row[j]) * row[j];
    }
    hs[k] = a;
    hq[k] = b;
  }
  double sum = 0.0, sq = 0.0;
  for (int k = 0; k < kPatchSide; ++k) {
    sum += hs[k];
    sq += hq[k];
  }
  const double mean = sum / kPatchSize;
  return {mean, sq - sum * mean};
}

// Random events: every pixel fires a few times at random times in [0, span), some never.
void random_maps(ArcStarDetector& maps, std::int64_t span_us, std::uint64_t seed) {
  const SensorSize s = maps.sensor();
  Rng rng(seed);
  struct E {
    std::int64_t t;
    int x, y;
    bool p;
  };
  std::vector<E> ev;
  for (int y = 0; y < s.height_px; ++y) {
    for (int x = 0; x < s.width_px; ++x) {
      const int n = static_cast<int>(rng.uniform_index(4));  // 0: never
      for (int k = 0; k < n; ++k) {
        ev.push_back({static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(span_us))), x, y,
                      rng.uniform_index(2) == 0});
      }
    }
  }
  std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
  for (const E& e : ev) maps.process(e.t, e.x, e.y, e.p);
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }
bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

class SurfaceMemo : public ::testing::TestWithParam<DescriptorSmoothing> {};

TEST_P(SurfaceMemo, ValuesAndWindowSumsAreThoseOfBlocks) {
  const SensorSize s{77, 43};  // not a multiple of the memo tiles
  ArcStarDetector maps(s, 5'000);
  random_maps(maps, 200'000, 11);
  TimeSurfaceConfig cfg;
  cfg.decay_us = 30'000;
  cfg.smoothing = GetParam();
  const RectificationLut lut = identity_lut(s);
  const RectifiedTimeSurface ts(lut, s, cfg);
  const int m = ts.margin();
  for (const std::int64_t t : {std::int64_t{150'000}, std::int64_t{210'000}}) {
    // The reference: one block over every valid centre, scanned like the old BlockScorer.
    const int u0 = m - kPatchRadius, v0 = m - kPatchRadius;
    const int cols = s.width_px - 2 * u0, rows = s.height_px - 2 * v0;
    std::vector<float> scratch, block;
    ts.block(maps, t, u0, v0, cols, rows, &scratch, &block);
    const SurfaceView sv = ts.windows(maps, t, m, m, s.width_px - 1 - m, s.height_px - 1 - m);
    int mismatches = 0;
    for (int r = 0; r < rows; ++r) {
      for (int q = 0; q < cols; ++q) {
        const float want = block[static_cast<std::size_t>(r * cols + q)];
        if (!same_bits(*sv.at(u0 + q, v0 + r), want)) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0) << "values, t " << t;
    mismatches = 0;
    for (int v = m; v < s.height_px - m; ++v) {
      for (int u = m; u < s.width_px - m; ++u) {
        const WindowStats w = reference_window(block, cols, u - kPatchRadius - u0, v - kPatchRadius - v0);
        const std::ptrdiff_t i = sv.index(u, v);
        if (!same_bits(sv.mean[i], w.mean) || !same_bits(sv.ss[i], w.ss)) ++mismatches;
      }
    }
    EXPECT_EQ(mismatches, 0) << "window sums, t " << t;
  }
}

TEST(SurfaceMemoBilinear, ValuesAreThoseOfBlocks) {
  // Bilinear sampling through a rectification with fractional raw positions (a rotation and a shifted
  // principal point; some rectified pixels fall outside the raw image): the memo (vectorised where
  // the CPU allows) holds bit for bit the values of block() (scalar tau() per pixel). The same with
  // nearest sampling.
  const SensorSize s{77, 43};
  ArcStarDetector maps(s, 5'000);
  random_maps(maps, 200'000, 12);
  const CameraModel cam(s, {200.0, 200.0, s.width_px / 2.0, s.height_px / 2.0}, DistortionModel::None, {});
  const RectificationLut lut(cam, SO3::exp(Vec3(0.004, -0.006, 0.02)),
                             {201.0, 199.0, s.width_px / 2.0 + 0.37, s.height_px / 2.0 - 0.21}, s);
  for (const auto& [smoothing, sampling] : {std::pair{DescriptorSmoothing::None, TimeSurfaceSampling::Bilinear},
                                            std::pair{DescriptorSmoothing::Box3, TimeSurfaceSampling::Bilinear},
                                            std::pair{DescriptorSmoothing::Box3, TimeSurfaceSampling::Nearest}}) {
    TimeSurfaceConfig cfg;
    cfg.decay_us = 30'000;
    cfg.smoothing = smoothing;
    cfg.sampling = sampling;
    const RectifiedTimeSurface ts(lut, s, cfg);
    const int m = ts.margin();
    for (const std::int64_t t : {std::int64_t{150'000}, std::int64_t{210'000}, std::int64_t{2'000'000}}) {
      const int u0 = m - kPatchRadius, v0 = m - kPatchRadius;
      const int cols = s.width_px - 2 * u0, rows = s.height_px - 2 * v0;
      std::vector<float> scratch, block;
      ts.block(maps, t, u0, v0, cols, rows, &scratch, &block);
      const SurfaceView sv = ts.values(maps, t, u0, v0, u0 + cols - 1, v0 + rows - 1);
      int mismatches = 0, nonzero = 0;
      for (int r = 0; r < rows; ++r) {
        for (int q = 0; q < cols; ++q) {
          const float want = block[static_cast<std::size_t>(r * cols + q)];
          if (!same_bits(*sv.at(u0 + q, v0 + r), want)) ++mismatches;
          nonzero += want != 0.0F ? 1 : 0;
        }
      }
      EXPECT_EQ(mismatches, 0) << "t " << t;
      if (t < 1'000'000) {
        EXPECT_GT(nonzero, rows * cols / 2) << "t " << t;
      }
    }
  }
}

TEST_P(SurfaceMemo, ForgetsOnNewEventsAndOtherTimes) {
  const SensorSize s{40, 30};
  ArcStarDetector maps(s, 5'000);
  TimeSurfaceConfig cfg;
  cfg.smoothing = GetParam();
  const RectificationLut lut = identity_lut(s);
  const RectifiedTimeSurface ts(lut, s, cfg);
  EXPECT_EQ(*ts.values(maps, 1'000, 20, 15, 20, 15).at(20, 15), 0.0F);
  maps.process(900, 20, 15, true);  // a new generation: the memo must not serve the old value
  const float fresh = *ts.values(maps, 1'000, 20, 15, 20, 15).at(20, 15);
  EXPECT_GT(fresh, 0.0F);
  const float later = *ts.values(maps, 20'000, 20, 15, 20, 15).at(20, 15);
  EXPECT_LT(later, fresh);
  std::vector<float> scratch, block;
  ts.block(maps, 20'000, 20, 15, 1, 1, &scratch, &block);
  EXPECT_TRUE(same_bits(later, block[0]));
}

INSTANTIATE_TEST_SUITE_P(Smoothing, SurfaceMemo,
                         ::testing::Values(DescriptorSmoothing::None, DescriptorSmoothing::Box3));

// The ZNCC of a descriptor with the 5x5 window of `block` at (q0, r0), as the old block scorer computed it.
double reference_score(const Descriptor& d, const std::vector<float>& block, int cols, int q0, int r0) {
  const auto [mean, ss] = reference_window(block, cols, q0, r0);
  if (ss <= 1e-8 * kPatchSize) return 0.0;
  double dsum = 0.0;
  for (const float v : d) dsum += v;
  float dot = 0.0F;
  for (int r = 0; r < kPatchSide; ++r) {
    for (int q = 0; q < kPatchSide; ++q) {
      dot +=
          d[static_cast<std::size_t>(r * kPatchSide + q)] * block[static_cast<std::size_t>((r0 + r) * cols + q0 + q)];
    }
  }
  return std::clamp((static_cast<double>(dot) - mean * dsum) / std::sqrt(ss), -1.0, 1.0);
}

TEST(SurfaceMemo, DenseWindowIsTheFirstMaximumOverAllWindows) {
  const SensorSize s{90, 70};
  ArcStarDetector before(s, 5'000), after(s, 5'000);
  random_maps(before, 200'000, 21);
  random_maps(after, 200'000, 22);
  TimeSurfaceConfig cfg;
  const RectificationLut lut = identity_lut(s);
  const RectifiedTimeSurface ts_before(lut, s, cfg), ts_after(lut, s, cfg);
  DenseRowScratch scratch;
  const std::int64_t t = 200'000;
  const int radius = 8;
  int checked = 0;
  for (int v = 12; v < 60; v += 5) {
    for (int u = 12; u < 80; u += 7) {
      Descriptor d{};
      if (!ts_before.descriptor(before, t, u, v, &d)) continue;
      // Brute force over the search window in scan order (rows, then columns), first strict maximum.
      const int m = ts_after.margin();
      const int u_lo = std::max(u - radius, m), u_hi = std::min(u + radius, s.width_px - 1 - m);
      const int v_lo = std::max(v - radius, m), v_hi = std::min(v + radius, s.height_px - 1 - m);
      const int u0 = u_lo - kPatchRadius, v0 = v_lo - kPatchRadius;
      const int cols = u_hi - u_lo + kPatchSide, rows = v_hi - v_lo + kPatchSide;
      std::vector<float> raw, block;
      ts_after.block(after, t, u0, v0, cols, rows, &raw, &block);
      double best = -std::numeric_limits<double>::infinity();
      int bu = 0, bv = 0;
      for (int y = v_lo; y <= v_hi; ++y) {
        for (int x = u_lo; x <= u_hi; ++x) {
          const double sc = reference_score(d, block, cols, x - kPatchRadius - u0, y - kPatchRadius - v0);
          if (sc > best) {
            best = sc;
            bu = x;
            bv = y;
          }
        }
      }
      // min_zncc below every score: the integer position must be the brute-force one.
      const auto p = match_dense_window(d, Vec2(u, v), ts_after, after, t,
                                        {.radius_px = radius, .min_zncc = -2.0, .subpixel = false}, &scratch);
      ASSERT_TRUE(p.has_value());
      EXPECT_EQ(*p, Vec2(bu, bv)) << u << "," << v;
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST(SurfaceMemo, DenseRowUniquenessKeepsTheResult) {
  // match_dense_row against a brute-force scan of every candidate (first maximum with d ascending,
  // uniqueness = the best score more than 2 px from the winner stays below ratio * best).
  const SensorSize s{90, 70};
  ArcStarDetector left(s, 5'000), right(s, 5'000);
  random_maps(left, 200'000, 31);
  random_maps(right, 200'000, 32);
  TimeSurfaceConfig cfg;
  const RectificationLut lut = identity_lut(s);
  const RectifiedTimeSurface ts_left(lut, s, cfg), ts_right(lut, s, cfg);
  DenseRowScratch scratch;
  const std::int64_t t = 200'000;
  const DisparityRange range{2.0, 30.0};
  int accepted = 0, unique_rejected = 0;
  for (const double ratio : {0.9, 0.97}) {
    for (const SubpixelMethod method : {SubpixelMethod::Lk, SubpixelMethod::Parabola}) {
      StereoMatchConfig sc;
      sc.min_zncc = 0.3;
      sc.max_second_ratio = ratio;
      sc.subpixel_method = method;
      for (int v = 6; v < 64; v += 3) {
        for (int u = 36; u < 84; u += 5) {
          FeaturePoint f;
          f.pos = Vec2(u, v);
          f.uc = u;
          f.vc = v;
          if (!ts_left.descriptor(left, t, u, v, &f.desc, &f.raw)) continue;
          const int m = ts_right.margin();
          const int d_lo = 2, d_hi = std::min(30, u - m);
          const int v_lo = std::max(v - 1, m), v_hi = std::min(v + 1, s.height_px - 1 - m);
          const int u0 = u - d_hi - kPatchRadius, v0 = v_lo - kPatchRadius;
          const int cols = d_hi - d_lo + kPatchSide, rows = v_hi - v_lo + kPatchSide;
          std::vector<float> raw, block;
          ts_right.block(right, t, u0, v0, cols, rows, &raw, &block);
          auto score_at = [&](int d, int y) {
            return reference_score(f.desc, block, cols, (u - d) - kPatchRadius - u0, y - kPatchRadius - v0);
          };
          double best = -std::numeric_limits<double>::infinity();
          int best_d = 0;
          for (int y = v_lo; y <= v_hi; ++y) {
            for (int d = d_lo; d <= d_hi; ++d) {
              if (score_at(d, y) > best) {
                best = score_at(d, y);
                best_d = d;
              }
            }
          }
          double second = -std::numeric_limits<double>::infinity();
          for (int y = v_lo; y <= v_hi; ++y) {
            for (int d = d_lo; d <= d_hi; ++d) {
              if (std::abs(d - best_d) > 2) second = std::max(second, score_at(d, y));
            }
          }
          const bool expect = best >= sc.min_zncc && second < ratio * best;
          const auto direct = match_dense_row(f, 0, ts_right, right, t, range, sc, &scratch);
          ASSERT_EQ(direct.has_value(), expect) << u << "," << v << " best " << best << " second " << second;
          if (!expect) {
            unique_rejected += best >= sc.min_zncc ? 1 : 0;
            continue;
          }
          ++accepted;
          EXPECT_NEAR(direct->score, best, 1e-6);
          // The sub-pixel step moves the integer winner by less than a pixel (parabola: half a pixel).
          EXPECT_LE(std::abs(direct->disparity_px() - best_d), method == SubpixelMethod::Lk ? 1.0 : 0.5)
              << u << "," << v;
        }
      }
    }
  }
  EXPECT_GT(accepted, 20);
  EXPECT_GT(unique_rejected, 20);
}

}  // namespace
}  // namespace esvo::frontend
