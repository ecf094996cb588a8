// Time surface, ZNCC, selection, stereo / temporal / circular matching on synthetic event maps.
#include <gtest/gtest.h>

#include <cmath>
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

// A random "time image" of blocks: block (i, j) of side `block` fired at a random time in [0, span).
struct TimeImage {
  int block = 4;
  std::vector<std::int64_t> t;  // per block
  int bx = 0, by = 0;
  TimeImage(int w, int h, int block_px, std::int64_t span_us, std::uint64_t seed) : block(block_px) {
    bx = w / block + 8;
    by = h / block + 8;
    Rng rng(seed);
    t.resize(static_cast<std::size_t>(bx * by));
    for (auto& v : t) v = static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(span_us)));
  }
  // Time of pixel (x, y) of the pattern (any integer, shifted pattern allowed).
  [[nodiscard]] std::int64_t at(int x, int y) const {
    const int i = ((x + 4 * block) / block) % bx;
    const int j = ((y + 4 * block) / block) % by;
    return t[static_cast<std::size_t>(j * bx + i)] + ((x * 7 + y * 13) % 17);
  }
};

// Feeds pixel (x, y) of the sensor the pattern's pixel (x + dx, y + dy), offset by t0, in time order.
void paint(ArcStarDetector& maps, const TimeImage& img, int dx, int dy, std::int64_t t0) {
  const SensorSize s = maps.sensor();
  struct E {
    std::int64_t t;
    int x, y;
  };
  std::vector<E> ev;
  for (int y = 0; y < s.height_px; ++y) {
    for (int x = 0; x < s.width_px; ++x) ev.push_back({t0 + img.at(x + dx, y + dy), x, y});
  }
  std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
  for (const E& e : ev) maps.process(e.t, e.x, e.y, true);
}

// Features with a descriptor on a grid of left pixels (u in [40, 110) step 9, v in [8, 52) step 7).
std::vector<FeaturePoint> grid_features(const RectifiedTimeSurface& ts, const ArcStarDetector& maps, std::int64_t t) {
  std::vector<FeaturePoint> out;
  for (int v = 8; v < 52; v += 7) {
    for (int u = 40; u < 110; u += 9) {
      FeaturePoint f;
      f.pos = Vec2(u, v);
      f.uc = u;
      f.vc = v;
      if (ts.descriptor(maps, t, u, v, &f.desc)) out.push_back(f);
    }
  }
  return out;
}

TEST(Zncc, IdenticalInvertedAffineConstant) {
  Rng rng(3);
  std::vector<float> a(25), inv(25), aff(25), flat(25, 0.7F);
  for (int i = 0; i < 25; ++i) {
    a[static_cast<std::size_t>(i)] = static_cast<float>(rng.uniform01());
    inv[static_cast<std::size_t>(i)] = 1.0F - a[static_cast<std::size_t>(i)];
    aff[static_cast<std::size_t>(i)] = 0.3F * a[static_cast<std::size_t>(i)] + 0.5F;
  }
  EXPECT_NEAR(zncc(a.data(), a.data(), 25), 1.0, 1e-6);
  EXPECT_NEAR(zncc(a.data(), inv.data(), 25), -1.0, 1e-6);
  EXPECT_NEAR(zncc(a.data(), aff.data(), 25), 1.0, 1e-6);
  const double c = zncc(a.data(), flat.data(), 25);
  EXPECT_FALSE(std::isnan(c));
  EXPECT_EQ(c, 0.0);
  Descriptor da{}, daff{}, dflat{};
  ASSERT_TRUE(normalize_patch(a.data(), 25, da.data()));
  ASSERT_TRUE(normalize_patch(aff.data(), 25, daff.data()));
  EXPECT_FALSE(normalize_patch(flat.data(), 25, dflat.data()));
  EXPECT_NEAR(descriptor_score(da, daff), 1.0, 1e-5);
  EXPECT_NEAR(descriptor_score(da, da), 1.0, 1e-5);
}

TEST(TimeSurface, ExponentialDecayOfTheLatestEventOfEitherPolarity) {
  const SensorSize s{20, 20};
  ArcStarDetector maps(s, 1000);
  maps.process(1000, 5, 5, true);
  maps.process(4000, 5, 5, false);  // latest: 4000, other polarity
  TimeSurfaceConfig cfg;
  cfg.decay_us = 10'000;
  cfg.smoothing = DescriptorSmoothing::None;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ts(lut, s, cfg);
  float v[2];
  ts.sample(maps, 14'000, 5, 5, 2, 1, v);
  EXPECT_NEAR(v[0], std::exp(-1.0), 1e-6);
  EXPECT_EQ(v[1], 0.0F);  // never an event
  // Box3: the mean of the 3x3 neighbourhood.
  cfg.smoothing = DescriptorSmoothing::Box3;
  RectifiedTimeSurface smooth(lut, s, cfg);
  std::vector<float> scratch, block;
  smooth.block(maps, 14'000, 5, 5, 1, 1, &scratch, &block);
  EXPECT_NEAR(block[0], std::exp(-1.0) / 9.0, 1e-6);
  // Windows leaving the image have no descriptor.
  Descriptor d{};
  EXPECT_FALSE(smooth.descriptor(maps, 14'000, 2, 10, &d));
  EXPECT_FALSE(smooth.descriptor(maps, 14'000, 10, 10, &d));  // flat: no events around
}

TEST(TimeSurface, BilinearSamplingInterpolatesTauBetweenRawPixels) {
  // The rectified grid is the raw one shifted by (+0.25, +0.5) px: rectified (u, v) reads raw
  // (u - 0.25, v - 0.5), i.e. between raw pixels.
  const SensorSize s{20, 20};
  const CameraModel raw(s, {200.0, 200.0, 10.0, 10.0}, DistortionModel::None, {});
  const RectificationLut lut(raw, SO3(), {200.0, 200.0, 10.25, 10.5}, s);
  ArcStarDetector maps(s, 1000);
  maps.process(4000, 5, 5, true);  // the only event: raw (5, 5)
  TimeSurfaceConfig cfg;
  cfg.decay_us = 10'000;
  cfg.smoothing = DescriptorSmoothing::None;
  cfg.sampling = TimeSurfaceSampling::Nearest;
  const RectifiedTimeSurface nearest(lut, s, cfg);
  cfg.sampling = TimeSurfaceSampling::Bilinear;
  const RectifiedTimeSurface bilinear(lut, s, cfg);
  float n[4], b[4];
  // Rect (5, 5) -> raw (4.75, 4.5); rect (6, 6) -> raw (5.75, 5.5).
  nearest.sample(maps, 14'000, 5, 5, 2, 2, n);
  bilinear.sample(maps, 14'000, 5, 5, 2, 2, b);
  const double tau = std::exp(-1.0);
  EXPECT_NEAR(n[0], tau, 1e-6);               // nearest raw pixel of (4.75, 4.5) is (5, 5)
  EXPECT_NEAR(b[0], 0.75 * 0.5 * tau, 1e-6);  // weight of (5, 5) in the 2x2 cell at (4, 4)
  EXPECT_NEAR(b[1], 0.25 * 0.5 * tau, 1e-6);  // rect (6, 5) -> raw (5.75, 4.5)
  EXPECT_NEAR(b[2], 0.75 * 0.5 * tau, 1e-6);  // rect (5, 6) -> raw (4.75, 5.5)
  EXPECT_NEAR(b[3], 0.25 * 0.5 * tau, 1e-6);
  float sum = 0.0F;
  for (float v : b) sum += v;
  EXPECT_NEAR(sum, tau, 1e-6);  // the event's weight is split, not lost or duplicated
  // The matchers' memo (values()) holds the same values as sample().
  const SurfaceView view = bilinear.values(maps, 14'000, 5, 5, 6, 6);
  EXPECT_EQ(*view.at(5, 5), b[0]);
  EXPECT_EQ(*view.at(6, 5), b[1]);
  EXPECT_EQ(*view.at(5, 6), b[2]);
  EXPECT_EQ(*view.at(6, 6), b[3]);
}

TEST(FeatureSelector, BucketingCapsAndDedupRadius) {
  FeatureConfig cfg;
  cfg.bucket_size_px = 16;
  cfg.max_per_bucket = 3;
  cfg.dedup_radius_px = 1.0;
  FeatureSelector sel({64, 48}, cfg);
  int accepted_bucket0 = 0;
  for (int i = 0; i < 20; ++i) {
    const Vec2 p(1.0 + 2.0 * (i % 7), 1.0 + 2.0 * (i / 7));  // all in bucket (0, 0), 2 px apart
    if (sel.admits(p, true)) {
      sel.accept(p);
      ++accepted_bucket0;
    }
  }
  EXPECT_EQ(accepted_bucket0, 3);
  // Other buckets are independent.
  EXPECT_TRUE(sel.admits(Vec2(20.0, 1.0), true));
  // Dedup: within 1 px of an accepted point is rejected (even without bucketing), beyond is kept.
  FeatureSelector dd({64, 48}, cfg);
  dd.accept(Vec2(30.0, 30.0));
  EXPECT_FALSE(dd.admits(Vec2(30.9, 30.0), false));
  EXPECT_FALSE(dd.admits(Vec2(30.0, 31.0), false));
  EXPECT_TRUE(dd.admits(Vec2(31.05, 30.0), false));
  EXPECT_TRUE(dd.admits(Vec2(30.0, 28.9), false));
  dd.clear();
  EXPECT_TRUE(dd.admits(Vec2(30.0, 30.0), false));
}

class DenseStereo : public ::testing::TestWithParam<DescriptorSmoothing> {};

TEST_P(DenseStereo, FindsTheKnownDisparity) {
  const SensorSize s{120, 60};
  const TimeImage img(s.width_px, s.height_px, 3, 40'000, 5);
  ArcStarDetector left(s, 50'000), right(s, 50'000);
  const int disparity = 9;
  paint(left, img, 0, 0, 0);
  paint(right, img, disparity, 0, 0);  // right pixel x sees pattern x + d: a point at u_L is at u_L - d
  TimeSurfaceConfig tcfg;
  tcfg.smoothing = GetParam();
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ls(lut, s, tcfg), rs(lut, s, tcfg);
  StereoMatchConfig cfg;
  cfg.max_row_diff_px = 1.0;
  const DisparityRange range{2.0, 30.0};
  DenseRowScratch scratch;
  const std::int64_t t = 40'100;
  int tried = 0, matched = 0;
  for (const FeaturePoint& f : grid_features(ls, left, t)) {
    ++tried;
    const auto m = match_dense_row(f, 0, rs, right, t, range, cfg, &scratch);
    if (!m) continue;
    ++matched;
    EXPECT_NEAR(m->disparity_px(), disparity, 0.5) << f.uc << "," << f.vc;
    EXPECT_DOUBLE_EQ(m->right.y(), f.vc);
    EXPECT_GT(m->score, 0.99);
  }
  EXPECT_GT(tried, 30);
  EXPECT_GE(matched, tried * 9 / 10);
  // Out of the disparity range: no match at the true disparity.
  FeaturePoint f;
  f.pos = Vec2(80, 30);
  f.uc = 80;
  f.vc = 30;
  ASSERT_TRUE(ls.descriptor(left, t, 80, 30, &f.desc));
  const auto m = match_dense_row(f, 0, rs, right, t, DisparityRange{12.0, 30.0}, cfg, &scratch);
  if (m) {
    EXPECT_GE(m->disparity_px(), 12.0 - 0.5);
    EXPECT_LT(m->score, 0.99);
  }
}

INSTANTIATE_TEST_SUITE_P(Smoothing, DenseStereo,
                         ::testing::Values(DescriptorSmoothing::None, DescriptorSmoothing::Box3));

TEST(DenseStereo, UniquenessRejectsRowsThatRepeat) {
  // A pattern periodic along the rows (period 15 px): disparities 9 and 24 match equally well.
  const SensorSize s{120, 60};
  const TimeImage img(s.width_px, s.height_px, 3, 40'000, 5);
  ArcStarDetector left(s, 50'000), right(s, 50'000);
  const auto paint_periodic = [&](ArcStarDetector& maps, int dx) {
    struct E {
      std::int64_t t;
      int x, y;
    };
    std::vector<E> ev;
    for (int y = 0; y < s.height_px; ++y) {
      for (int x = 0; x < s.width_px; ++x) ev.push_back({img.at((x + dx) % 15, y), x, y});
    }
    std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
    for (const E& e : ev) maps.process(e.t, e.x, e.y, true);
  };
  paint_periodic(left, 0);
  paint_periodic(right, 9);
  TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ls(lut, s, tcfg), rs(lut, s, tcfg);
  StereoMatchConfig cfg;
  const DisparityRange range{2.0, 30.0};
  DenseRowScratch scratch;
  const std::int64_t t = 40'100;
  int tried = 0, unchecked = 0, unique = 0;
  for (const FeaturePoint& f : grid_features(ls, left, t)) {
    ++tried;
    cfg.max_second_ratio = 1.0;
    if (match_dense_row(f, 0, rs, right, t, range, cfg, &scratch)) ++unchecked;
    cfg.max_second_ratio = 0.95;
    if (match_dense_row(f, 0, rs, right, t, range, cfg, &scratch)) ++unique;
  }
  EXPECT_GT(tried, 30);
  EXPECT_GE(unchecked, tried * 9 / 10);  // off: the first of the equal peaks wins
  EXPECT_EQ(unique, 0);
}

TEST(DenseWindow, FindsAShiftedPatch) {
  const SensorSize s{100, 80};
  const TimeImage img(s.width_px, s.height_px, 3, 40'000, 8);
  ArcStarDetector before(s, 50'000), after(s, 50'000);
  paint(before, img, 0, 0, 0);
  paint(after, img, -4, 3, 0);  // pixel (x, y) now sees pattern (x - 4, y + 3): content moved by (+4, -3)
  TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ts(lut, s, tcfg);
  DenseRowScratch scratch;
  const DenseWindowOptions search6{.radius_px = 6, .min_zncc = 0.8, .subpixel = true};
  int found = 0;
  for (int v = 20; v < 60; v += 9) {
    for (int u = 20; u < 80; u += 11) {
      Descriptor d{};
      RawPatch raw{};
      ASSERT_TRUE(ts.descriptor(before, 40'100, u, v, &d, &raw));
      const auto p = match_dense_window(d, Vec2(u + 1.0, v - 1.0), ts, after, 40'100, search6, &scratch);
      if (!p) continue;
      ++found;
      EXPECT_NEAR(p->x(), u + 4.0, 0.5);
      EXPECT_NEAR(p->y(), v - 3.0, 0.5);
      const auto by_ssd =
          match_dense_window(d, Vec2(u + 1.0, v - 1.0), ts, after, 40'100, search6, &scratch, nullptr, &raw);
      ASSERT_TRUE(by_ssd.has_value());
      EXPECT_NEAR(by_ssd->x(), u + 4.0, 0.5);
      EXPECT_NEAR(by_ssd->y(), v - 3.0, 0.5);
      // Outside the search window: not found at the true offset.
      const auto q = match_dense_window(d, Vec2(u - 6.0, v + 6.0), ts, after, 40'100,
                                        {.radius_px = 3, .min_zncc = 0.8, .subpixel = true}, &scratch);
      if (q) {
        EXPECT_GT((*q - Vec2(u + 4.0, v - 3.0)).norm(), 2.0);
      }
    }
  }
  EXPECT_GE(found, 25);
}

// The near-first search (near_radius_px) gives the full search's result when the match lies inside
// the near square, and falls back to the full square when the match lies on or beyond its border.
TEST(DenseWindow, NearFirstSearchFallsBackToTheFullSquare) {
  const SensorSize s{100, 80};
  const TimeImage img(s.width_px, s.height_px, 3, 40'000, 8);
  ArcStarDetector before(s, 50'000), after(s, 50'000);
  paint(before, img, 0, 0, 0);
  paint(after, img, -4, 3, 0);  // content moved by (+4, -3): (3, -2) from the prediction below
  TimeSurfaceConfig tcfg;
  const RectificationLut lut = identity_lut(s);
  RectifiedTimeSurface ts(lut, s, tcfg);
  DenseRowScratch scratch;
  int compared = 0;
  for (int v = 20; v < 60; v += 9) {
    for (int u = 20; u < 80; u += 11) {
      Descriptor d{};
      ASSERT_TRUE(ts.descriptor(before, 40'100, u, v, &d, nullptr));
      const Vec2 predicted(u + 1.0, v - 1.0);
      DenseWindowOptions full{.radius_px = 6, .min_zncc = 0.8, .subpixel = true, .method = SubpixelMethod::Lk};
      const auto want = match_dense_window(d, predicted, ts, after, 40'100, full, &scratch);
      if (!want || (*want - Vec2(u + 4.0, v - 3.0)).norm() > 0.5) continue;
      for (const int near : {1, 2, 3, 4, 5}) {
        DenseWindowOptions o = full;
        o.near_radius_px = near;
        Descriptor got_desc{}, want_desc{};
        const auto got = match_dense_window(d, predicted, ts, after, 40'100, o, &scratch, &got_desc);
        (void)match_dense_window(d, predicted, ts, after, 40'100, full, &scratch, &want_desc);
        ASSERT_TRUE(got.has_value()) << u << "," << v << " near " << near;
        EXPECT_EQ(*got, *want) << u << "," << v << " near " << near;
        EXPECT_EQ(got_desc, want_desc);
        ++compared;
      }
    }
  }
  EXPECT_GE(compared, 5 * 20);
}

TEST(CornerStereo, RowAndDisparityGates) {
  Rng rng(9);
  auto random_desc = [&] {
    std::array<float, 25> raw{};
    for (auto& x : raw) x = static_cast<float>(rng.uniform01());
    Descriptor d{};
    EXPECT_TRUE(normalize_patch(raw.data(), 25, d.data()));
    return d;
  };
  FeaturePoint l;
  l.pos = Vec2(50.0, 20.0);
  l.desc = random_desc();
  StereoMatchConfig cfg;
  cfg.max_row_diff_px = 1.0;
  std::vector<FeaturePoint> right(4);
  right[0].pos = Vec2(40.0, 22.5);  // same descriptor, wrong row
  right[0].desc = l.desc;
  right[1].pos = Vec2(55.0, 20.0);  // same descriptor, negative disparity
  right[1].desc = l.desc;
  right[2].pos = Vec2(38.0, 20.5);  // same descriptor, d = 12
  right[2].desc = l.desc;
  right[3].pos = Vec2(45.0, 20.0);  // other descriptor
  right[3].desc = random_desc();
  cfg.min_zncc = 0.8;
  const auto m = match_corner_row(l, 7, right, DisparityRange{2.0, 30.0}, cfg);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->right, Vec2(38.0, 20.5));
  EXPECT_EQ(m->left_index, 7u);
  EXPECT_FALSE(match_corner_row(l, 7, right, DisparityRange{2.0, 10.0}, cfg).has_value());
}

// --- temporal + circular ----------------------------------------------------------------------

struct Quad {
  std::vector<StereoFeature> prev, cur;
  std::vector<FeaturePoint> cur_left;
};

Descriptor random_descriptor(Rng& rng) {
  std::array<float, 25> raw{};
  for (auto& x : raw) x = static_cast<float>(rng.uniform01());
  Descriptor d{};
  (void)normalize_patch(raw.data(), 25, d.data());
  return d;
}

// n features; each keeps its left and right descriptors between frames and moves by `shift`.
Quad consistent_quads(int n, const Vec2& shift, Rng& rng) {
  Quad q;
  for (int i = 0; i < n; ++i) {
    StereoFeature p;
    p.left = Vec2(20.0 + 25.0 * i, 40.0);
    p.right = p.left - Vec2(10.0, 0.0);
    p.desc_left = random_descriptor(rng);
    p.desc_right = random_descriptor(rng);
    q.prev.push_back(p);
    StereoFeature c = p;
    c.left += shift;
    c.right += shift;
    c.left_index = static_cast<std::uint32_t>(i);
    q.cur.push_back(c);
    FeaturePoint f;
    f.pos = c.left;
    f.desc = c.desc_left;
    q.cur_left.push_back(f);
  }
  return q;
}

TEST(Circular, ShiftedPatternIsTemporallyMatched) {
  Rng rng(1);
  const Vec2 shift(4.0, -3.0);
  Quad q = consistent_quads(6, shift, rng);
  std::vector<PredictedFeature> pred =
      predict_features(q.prev, RectifiedStereoCamera{200.0, 100.0, 60.0, 0.1}, nullptr);
  const CircularResult r =
      circular_match(q.prev, pred, q.cur_left, q.cur, TemporalMatchConfig{}, CircularMatchConfig{});
  EXPECT_EQ(r.temporal_matches, 6u);
  ASSERT_EQ(r.quads.size(), 6u);
  for (std::size_t i = 0; i < r.quads.size(); ++i) {
    EXPECT_EQ(r.quads[i].id, i);
    EXPECT_EQ(r.quads[i].cur_left - r.quads[i].prev_left, shift);
    EXPECT_EQ(r.quads[i].cur_right - r.quads[i].prev_right, shift);
  }
  // Beyond the search radius around the prediction: no temporal match.
  TemporalMatchConfig tight;
  tight.search_radius_px = 4.0;
  EXPECT_EQ(circular_match(q.prev, pred, q.cur_left, q.cur, tight, CircularMatchConfig{}).quads.size(), 0u);
  // A prediction that moves the search region onto the features brings them back.
  for (auto& p : pred) {
    p.left += shift;
    p.right += shift;
  }
  EXPECT_EQ(circular_match(q.prev, pred, q.cur_left, q.cur, tight, CircularMatchConfig{}).quads.size(), 6u);
}

TEST(Circular, WrongLoopIsRejected) {
  Rng rng(2);
  Quad q = consistent_quads(3, Vec2(1.0, 0.0), rng);
  // Current stereo match 0 claims prev feature 2's right descriptor: L(t)0 -> R(t)0 -> R(t-dt)2 ->
  // L(t-dt)2 -> L(t)2, which is 50 px from where the loop started.
  q.cur[0].desc_right = q.prev[2].desc_right;
  q.cur[0].right = q.prev[2].right + Vec2(1.0, 0.0);
  TemporalMatchConfig tcfg;
  tcfg.search_radius_px = 60.0;
  const auto pred = predict_features(q.prev, RectifiedStereoCamera{200.0, 100.0, 60.0, 0.1}, nullptr);
  const CircularResult r = circular_match(q.prev, pred, q.cur_left, q.cur, tcfg, CircularMatchConfig{});
  EXPECT_EQ(r.temporal_matches, 3u);  // the left chains are all fine
  ASSERT_EQ(r.quads.size(), 2u);      // ... but the loop of 0 does not close
  EXPECT_EQ(r.quads[0].id, 1u);
  EXPECT_EQ(r.quads[1].id, 2u);
}

TEST(Circular, PredictionUsesTheTriangulatedPoint) {
  // A point 2 m ahead; the camera moves 0.1 m to the right: the image moves left by f * 0.1 / 2.
  const RectifiedStereoCamera cam{200.0, 100.0, 60.0, 0.1};
  StereoFeature p;
  p.left = Vec2(130.0, 70.0);
  p.right = p.left - Vec2(cam.f * cam.baseline_m / 2.0, 0.0);
  const SE3 T_cur_prev(SO3(), Vec3(-0.1, 0.0, 0.0));  // p_cur = p_prev - (0.1, 0, 0)
  const auto pred = predict_features({p}, cam, &T_cur_prev);
  ASSERT_TRUE(pred[0].valid);
  EXPECT_NEAR(pred[0].left.x(), 130.0 - 10.0, 1e-9);
  EXPECT_NEAR(pred[0].right.x(), p.right.x() - 10.0, 1e-9);
  EXPECT_NEAR(pred[0].left.y(), 70.0, 1e-9);
  const SE3 behind(SO3(), Vec3(0.0, 0.0, -5.0));
  EXPECT_FALSE(predict_features({p}, cam, &behind)[0].valid);
}

}  // namespace
}  // namespace esvo::frontend
