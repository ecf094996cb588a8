// The approximate strided dense searches (temporal search_stride, stereo search_stride).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/frontend/matching.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "esvo/io/json_visitors.hpp"

namespace esvo::frontend {
namespace {

RectificationLut identity_lut(SensorSize size) {
  const CameraModel cam(size, {200.0, 200.0, size.width_px / 2.0, size.height_px / 2.0}, DistortionModel::None, {});
  return RectificationLut(cam, SO3(), cam.intrinsics(), size);
}

// Feeds every pixel (x, y) one event at time t(x, y), in time order.
template <class F>
void paint(ArcStarDetector& maps, F&& t_of) {
  const SensorSize s = maps.sensor();
  struct E {
    std::int64_t t;
    int x, y;
  };
  std::vector<E> ev;
  for (int y = 0; y < s.height_px; ++y) {
    for (int x = 0; x < s.width_px; ++x) ev.push_back({t_of(x, y), x, y});
  }
  std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
  for (const E& e : ev) maps.process(e.t, e.x, e.y, true);
}

// A smooth time image: Gaussian bumps (sigma 2.5 px, newer times at their centres) every 20 px, a
// different height each. The score of the window at a bump's centre against the windows around it
// falls off smoothly with the distance: one peak, at the bump.
struct SmoothImage {
  static constexpr int kSpacing = 20;
  [[nodiscard]] std::int64_t at(int x, int y) const {
    const int i = static_cast<int>(std::floor(static_cast<double>(x) / kSpacing + 0.5));
    const int j = static_cast<int>(std::floor(static_cast<double>(y) / kSpacing + 0.5));
    const double dx = x - i * kSpacing, dy = y - j * kSpacing;
    const double height = 20'000.0 + 1'000.0 * ((i * 7 + j * 3) % 11);
    return 5'000 + static_cast<std::int64_t>(std::lround(height * std::exp(-(dx * dx + dy * dy) / (2.0 * 2.5 * 2.5))));
  }
};

// Random per-pixel times (no smoothness at all).
struct RandomImage {
  int w, h;
  std::vector<std::int64_t> t;
  RandomImage(int w_, int h_, std::uint64_t seed) : w(w_), h(h_), t(static_cast<std::size_t>(w_ * h_)) {
    Rng rng(seed);
    for (auto& v : t) v = static_cast<std::int64_t>(rng.uniform_index(40'000));
  }
  [[nodiscard]] std::int64_t at(int x, int y) const { return t[static_cast<std::size_t>(y * w + x)]; }
};

// Reference by brute force on ts.descriptor + descriptor_score: the integer argmax (first strict
// maximum in raster order) of the window, exhaustive (stride 1) or on the grid of step s through
// the centre, then the +-(s-1) neighbourhood of the grid's best.
struct Best {
  int u = 0, v = 0;
  double score = -std::numeric_limits<double>::infinity();
};
Best reference_window(const Descriptor& d, int cu, int cv, int radius, int s, const RectifiedTimeSurface& ts,
                      const ArcStarDetector& maps, std::int64_t t) {
  const int m = ts.margin();
  const SensorSize rs = ts.rect_size();
  const int u_lo = std::max(cu - radius, m), u_hi = std::min(cu + radius, rs.width_px - 1 - m);
  const int v_lo = std::max(cv - radius, m), v_hi = std::min(cv + radius, rs.height_px - 1 - m);
  auto scan = [&](int a_lo, int a_hi, int b_lo, int b_hi, int step, bool on_grid) {
    Best b;
    for (int v = b_lo; v <= b_hi; ++v) {
      if (on_grid && (v - cv) % step != 0) continue;
      for (int u = a_lo; u <= a_hi; ++u) {
        if (on_grid && (u - cu) % step != 0) continue;
        Descriptor w{};
        const double sc = ts.descriptor(maps, t, u, v, &w) ? descriptor_score(d, w) : 0.0;
        if (sc > b.score) b = {u, v, sc};
      }
    }
    return b;
  };
  if (s == 1) return scan(u_lo, u_hi, v_lo, v_hi, 1, false);
  Best c = scan(u_lo, u_hi, v_lo, v_hi, s, true);
  if (!std::isfinite(c.score)) c = {std::clamp(cu, u_lo, u_hi), std::clamp(cv, v_lo, v_hi), 0.0};  // no grid point
  return scan(std::max(u_lo, c.u - (s - 1)), std::min(u_hi, c.u + (s - 1)), std::max(v_lo, c.v - (s - 1)),
              std::min(v_hi, c.v + (s - 1)), 1, false);
}

TEST(DenseWindowStride, MatchesTheBruteForceDefinitionOnRandomSurfaces) {
  const SensorSize s{64, 48};
  const TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  DenseRowScratch scratch;
  int compared = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const RandomImage img(s.width_px, s.height_px, seed);
    const RandomImage other(s.width_px, s.height_px, seed + 100);
    ArcStarDetector a(s, 50'000), b(s, 50'000);
    paint(a, [&](int x, int y) { return img.at(x, y); });
    paint(b, [&](int x, int y) { return other.at(x, y); });
    RectifiedTimeSurface ta(lut, s, tcfg), tb(lut, s, tcfg);
    const std::int64_t t = 40'100;
    Rng rng(seed);
    for (int k = 0; k < 12; ++k) {
      const int u = 8 + static_cast<int>(rng.uniform_index(48)), v = 8 + static_cast<int>(rng.uniform_index(32));
      Descriptor d{};
      ASSERT_TRUE(ta.descriptor(a, t, u, v, &d));
      // Centres near the border too (clipped windows).
      const int cu = static_cast<int>(rng.uniform_index(64)), cv = static_cast<int>(rng.uniform_index(48));
      for (const int stride : {1, 2, 3}) {
        const Best ref = reference_window(d, cu, cv, 6, stride, tb, b, t);
        const auto p =
            match_dense_window(d, Vec2(cu, cv), tb, b, t,
                               {.radius_px = 6, .min_zncc = -1.0, .subpixel = false, .stride = stride}, &scratch);
        if (!std::isfinite(ref.score)) {
          EXPECT_FALSE(p.has_value());
          continue;
        }
        ASSERT_TRUE(p.has_value()) << stride;
        ++compared;
        // The same winner (up to exact ties of two formulas of the same ZNCC).
        Descriptor w{};
        const double sc =
            tb.descriptor(b, t, static_cast<int>(p->x()), static_cast<int>(p->y()), &w) ? descriptor_score(d, w) : 0.0;
        EXPECT_NEAR(sc, ref.score, 1e-6) << "stride " << stride << " at " << cu << "," << cv;
      }
    }
  }
  EXPECT_GT(compared, 90);
}

TEST(DenseWindowStride, FindsTheKnownShiftOnASmoothSurface) {
  const SensorSize s{100, 80};
  ArcStarDetector before(s, 50'000), after(s, 50'000);
  const int sx = 3, sy = -1;  // content moved by (+3, -1): odd, off the stride-2 grid
  const SmoothImage img;
  paint(before, [&](int x, int y) { return img.at(x, y); });
  paint(after, [&](int x, int y) { return img.at(x - sx, y - sy); });
  const TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface tb(lut, s, tcfg), ta(lut, s, tcfg);
  DenseRowScratch scratch;
  int found = 0;
  for (int v = 20; v <= 60; v += SmoothImage::kSpacing) {
    for (int u = 20; u <= 80; u += SmoothImage::kSpacing) {
      Descriptor d{};
      ASSERT_TRUE(tb.descriptor(before, 40'100, u, v, &d));
      for (const int stride : {1, 2, 3}) {
        const auto p =
            match_dense_window(d, Vec2(u, v), ta, after, 40'100,
                               {.radius_px = 6, .min_zncc = 0.8, .subpixel = false, .stride = stride}, &scratch);
        ASSERT_TRUE(p.has_value()) << u << "," << v << " stride " << stride;
        ++found;
        EXPECT_EQ(p->x(), u + sx) << "stride " << stride;
        EXPECT_EQ(p->y(), v + sy) << "stride " << stride;
      }
    }
  }
  EXPECT_EQ(found, 3 * 3 * 4);
}

TEST(DenseWindowStride, AStrideAboveTheRadiusActsAsTheRadius) {
  const SensorSize s{64, 48};
  const RandomImage img(s.width_px, s.height_px, 7), other(s.width_px, s.height_px, 8);
  ArcStarDetector a(s, 50'000), b(s, 50'000);
  paint(a, [&](int x, int y) { return img.at(x, y); });
  paint(b, [&](int x, int y) { return other.at(x, y); });
  const TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ta(lut, s, tcfg), tb(lut, s, tcfg);
  DenseRowScratch scratch;
  for (int u = 12; u < 52; u += 7) {
    Descriptor d{};
    ASSERT_TRUE(ta.descriptor(a, 40'100, u, 24, &d));
    const auto p3 = match_dense_window(
        d, Vec2(u, 24), tb, b, 40'100,
        {.radius_px = 3, .min_zncc = -1.0, .subpixel = true, .method = SubpixelMethod::Lk, .stride = 3}, &scratch);
    const auto p16 = match_dense_window(
        d, Vec2(u, 24), tb, b, 40'100,
        {.radius_px = 3, .min_zncc = -1.0, .subpixel = true, .method = SubpixelMethod::Lk, .stride = 16}, &scratch);
    ASSERT_EQ(p3.has_value(), p16.has_value());
    if (p3) {
      EXPECT_EQ(*p3, *p16);
    }
  }
}

TEST(DenseRowStride, FindsTheKnownDisparityOnASmoothSurface) {
  const SensorSize s{120, 60};
  ArcStarDetector left(s, 50'000), right(s, 50'000);
  const int disparity = 9;  // odd: off the stride-2 grid of disparities from d_lo = 2
  const SmoothImage img;
  paint(left, [&](int x, int y) { return img.at(x, y); });
  paint(right, [&](int x, int y) { return img.at(x + disparity, y); });
  const TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ls(lut, s, tcfg), rs(lut, s, tcfg);
  DenseRowScratch scratch;
  const DisparityRange range{2.0, 19.0};  // the next bump's copy (d = 29) outside
  int matched = 0;
  for (int v = 20; v <= 40; v += SmoothImage::kSpacing) {
    for (int u = 40; u <= 100; u += SmoothImage::kSpacing) {
      FeaturePoint f;
      f.pos = Vec2(u, v);
      f.uc = u;
      f.vc = v;
      ASSERT_TRUE(ls.descriptor(left, 40'100, u, v, &f.desc));
      for (const int stride : {1, 2, 3}) {
        StereoMatchConfig cfg;
        cfg.subpixel = false;
        cfg.search_stride = stride;
        const auto m = match_dense_row(f, 0, rs, right, 40'100, range, cfg, &scratch);
        ASSERT_TRUE(m.has_value()) << u << "," << v << " stride " << stride;
        ++matched;
        EXPECT_EQ(m->disparity_px(), disparity) << u << "," << v << " stride " << stride;
        EXPECT_EQ(m->right.y(), v);
      }
    }
  }
  EXPECT_EQ(matched, 3 * 2 * 4);
}

// lk_max_iterations bounds the Gauss-Newton steps of the sub-pixel refinement: on a fractional
// disparity one step stops short of where the default number of steps converges.
TEST(DenseRowStride, LkMaxIterationsBoundsTheRefinement) {
  const SensorSize s{120, 60};
  ArcStarDetector left(s, 50'000), right(s, 50'000);
  const double disparity = 9.35;
  auto bumps = [](double x, double y) {
    const double i = std::floor(x / SmoothImage::kSpacing + 0.5), j = std::floor(y / SmoothImage::kSpacing + 0.5);
    const double dx = x - i * SmoothImage::kSpacing, dy = y - j * SmoothImage::kSpacing;
    return std::int64_t{5'000} + std::lround(25'000.0 * std::exp(-(dx * dx + dy * dy) / (2.0 * 3.5 * 3.5)));
  };
  paint(left, [&](int x, int y) { return bumps(x, y); });
  paint(right, [&](int x, int y) { return bumps(x + disparity, y); });
  const TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ls(lut, s, tcfg), rs(lut, s, tcfg);
  DenseRowScratch scratch;
  const DisparityRange range{2.0, 19.0};
  int shorter = 0, features = 0;
  for (int v = 20; v <= 40; v += SmoothImage::kSpacing) {
    for (int u = 40; u <= 100; u += SmoothImage::kSpacing) {
      FeaturePoint f;
      f.pos = Vec2(u, v);
      f.uc = u;
      f.vc = v;
      ASSERT_TRUE(ls.descriptor(left, 40'100, u, v, &f.desc));
      auto disparity_with = [&](int iterations) {
        StereoMatchConfig cfg;
        cfg.subpixel_method = SubpixelMethod::Lk;
        cfg.lk_max_iterations = iterations;
        const auto m = match_dense_row(f, 0, rs, right, 40'100, range, cfg, &scratch);
        return m ? m->disparity_px() : std::numeric_limits<double>::quiet_NaN();
      };
      const double one = disparity_with(1), converged = disparity_with(kLkMaxIterations);
      ASSERT_TRUE(std::isfinite(one) && std::isfinite(converged)) << u << "," << v;
      ++features;
      EXPECT_NEAR(converged, disparity, 0.05) << u << "," << v;
      EXPECT_LE(std::abs(converged - disparity), std::abs(one - disparity) + 1e-9) << u << "," << v;
      shorter += one != converged ? 1 : 0;
    }
  }
  EXPECT_EQ(features, 2 * 4);
  EXPECT_GT(shorter, features / 2);
}

TEST(StrideConfig, DefaultsAreExactAndOutOfRangeValuesAreConfigErrors) {
  EXPECT_EQ(TemporalMatchConfig{}.search_stride, 1);
  EXPECT_EQ(StereoMatchConfig{}.search_stride, 1);
  EXPECT_EQ(
      config::parse_struct<TemporalMatchConfig>(config::Json::parse(R"({"search_stride": 3})"), "t.json").search_stride,
      3);
  for (const char* bad : {R"({"lk_max_iterations": 0})", R"({"lk_max_iterations": 51})"}) {
    EXPECT_THROW((void)config::parse_struct<StereoMatchConfig>(config::Json::parse(bad), "s.json"), ConfigError) << bad;
  }
  for (const char* bad : {R"({"search_stride": 0})", R"({"search_stride": -2})", R"({"search_stride": 17})",
                          R"({"search_stride": 1.5})"}) {
    EXPECT_THROW((void)config::parse_struct<TemporalMatchConfig>(config::Json::parse(bad), "t.json"), ConfigError)
        << bad;
    EXPECT_THROW((void)config::parse_struct<StereoMatchConfig>(config::Json::parse(bad), "s.json"), ConfigError) << bad;
  }
}

}  // namespace
}  // namespace esvo::frontend
