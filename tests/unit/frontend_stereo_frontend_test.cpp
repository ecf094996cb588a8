// StereoFrontend end to end on synthetic stereo event streams with a known disparity and motion.
#include <gtest/gtest.h>

#include <algorithm>
#include <initializer_list>
#include <utility>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/stereo_frontend.hpp"

namespace esvo::frontend {
namespace {

constexpr int kW = 160, kH = 120;
constexpr int kDisparity = 8;

StereoRig test_rig() {
  const PinholeIntrinsics K{200.0, 200.0, kW / 2.0, kH / 2.0};
  const CameraModel cam({kW, kH}, K, DistortionModel::None, {});
  // The right camera sits 0.1 m to the right: f b = 20 px m; disparity 8 px = 2.5 m.
  return make_rectified_rig(cam, cam, SE3(SO3(), Vec3(-0.1, 0.0, 0.0)), K, {kW, kH});
}

RectificationLut lut_of(const StereoRig& rig, bool left) {
  return RectificationLut(left ? rig.left : rig.right, left ? rig.R_rect_left : rig.R_rect_right, rig.K_rect,
                          rig.rect_size);
}

// Blocks of `block` px fired at random times in [0, span) (plus a small per-pixel jitter).
struct Pattern {
  int block = 5;
  int n = 64;
  std::vector<std::int64_t> t;
  Pattern(std::uint64_t seed, std::int64_t span_us) {
    Rng rng(seed);
    t.resize(static_cast<std::size_t>(n * n));
    for (auto& v : t) v = static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(span_us)));
  }
  [[nodiscard]] std::int64_t at(int x, int y) const {
    const int i = (x + 20 * block) / block % n;
    const int j = (y + 20 * block) / block % n;
    return t[static_cast<std::size_t>(j * n + i)] + (x * 7 + y * 13) % 23;
  }
};

// One camera's events: pixel (x, y) sees the pattern at (x - sx + dx, y - sy), at t0 + pattern time.
EventChunk stream(const Pattern& p, int sx, int sy, int dx, std::int64_t t0) {
  struct E {
    std::int64_t t;
    int x, y;
  };
  std::vector<E> ev;
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) ev.push_back({t0 + p.at(x - sx + dx, y - sy), x, y});
  }
  std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
  EventChunk c;
  for (const E& e : ev) c.push_back({e.t, static_cast<std::uint16_t>(e.x), static_cast<std::uint16_t>(e.y), 1});
  return c;
}

struct StreamRun {
  std::vector<FrameResult> frames;
  std::vector<StereoFeature> first_stereo;
  std::size_t first_features = 0;  // the first frame's left features (selected by then if deferred)
};

// Frame k: the pattern shifted by k * (3, 2) px, events in [k * 100 ms, k * 100 ms + 40 ms).
StreamRun run_frames(int frames, const FrontendConfig& cfg, std::size_t max_chunk = 0) {
  const StereoRig rig = test_rig();
  StereoFrontend fe(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  const Pattern pattern(17, 40'000);
  StreamRun run;
  for (int k = 0; k < frames; ++k) {
    const std::int64_t t0 = k * 100'000;
    const EventChunk left = stream(pattern, 3 * k, 2 * k, 0, t0);
    const EventChunk right = stream(pattern, 3 * k, 2 * k, kDisparity, t0);
    const std::size_t step = max_chunk == 0 ? left.size() : max_chunk;
    for (std::size_t b = 0; b < left.size(); b += step) {
      fe.process(CameraId::Left, left, b, std::min(left.size(), b + step));
      fe.process(CameraId::Right, right, b, std::min(right.size(), b + step));
    }
    run.frames.push_back(fe.make_frame(t0 + 40'100, nullptr));
    if (k == 0) {
      run.first_stereo = fe.previous_features();
      run.first_features = fe.current_left_features().size();
    }
    EXPECT_LE(fe.buffered_corners(CameraId::Left), static_cast<std::size_t>(cfg.features.max_buffered_corners));
  }
  return run;
}

// Frame k of run_frames' stream, fed whole to each frontend in turn; their frames, in that order.
std::vector<FrameResult> feed_frame(int k, std::initializer_list<StereoFrontend*> frontends) {
  const Pattern pattern(17, 40'000);
  const std::int64_t t0 = k * 100'000;
  const EventChunk left = stream(pattern, 3 * k, 2 * k, 0, t0);
  const EventChunk right = stream(pattern, 3 * k, 2 * k, kDisparity, t0);
  std::vector<FrameResult> frames;
  for (StereoFrontend* fe : frontends) {
    fe->process(CameraId::Left, left, 0, left.size());
    fe->process(CameraId::Right, right, 0, right.size());
    frames.push_back(fe->make_frame(t0 + 40'100, nullptr));
  }
  return frames;
}

TEST(StereoFrontend, StereoMatchesAtTheKnownDisparity) {
  for (const StereoMode mode : {StereoMode::DenseRow, StereoMode::Corners}) {
    FrontendConfig cfg;
    cfg.stereo.mode = mode;
    const StreamRun run = run_frames(1, cfg);
    const FrameStats& s = run.frames[0].stats;
    EXPECT_GT(s.corners_left, 50u);
    // Dense row stereo with dense tracking selects and matches a frame's features only once it is
    // the reference.
    EXPECT_EQ(s.reference_deferred, mode == StereoMode::DenseRow);
    EXPECT_EQ(s.features_left, s.reference_deferred ? 0u : run.first_features);
    EXPECT_GT(run.first_features, 30u);
    EXPECT_LE(run.first_features, s.corners_left);
    EXPECT_EQ(s.stereo_matches, s.reference_deferred ? 0u : static_cast<std::uint32_t>(run.first_stereo.size()));
    ASSERT_GT(run.first_stereo.size(), 20u) << "mode " << static_cast<int>(mode);
    int good = 0;
    for (const StereoFeature& f : run.first_stereo) {
      if (std::abs(f.disparity_px() - kDisparity) <= 0.5 && std::abs(f.right.y() - f.left.y()) <= 0.5) ++good;
    }
    EXPECT_GE(good, static_cast<int>(run.first_stereo.size()) * 9 / 10) << "mode " << static_cast<int>(mode);
    EXPECT_EQ(s.temporal_matches, 0u);  // no previous frame yet
    EXPECT_TRUE(run.frames[0].quads.empty());
  }
}

class TemporalModes : public ::testing::TestWithParam<TemporalMode> {};

TEST_P(TemporalModes, ShiftedPatternIsCircularlyMatched) {
  FrontendConfig cfg;
  cfg.temporal.mode = GetParam();
  const StreamRun run = run_frames(3, cfg);
  for (int k = 1; k < 3; ++k) {
    const FrameResult& f = run.frames[static_cast<std::size_t>(k)];
    EXPECT_GT(f.stats.temporal_matches, 10u);
    ASSERT_GT(f.quads.size(), 10u) << "frame " << k;
    EXPECT_EQ(f.stats.circular_matches, f.quads.size());
    int good = 0;
    for (const QuadMatch& q : f.quads) {
      const Vec2 motion = q.cur_left - q.prev_left;
      const bool ok = (motion - Vec2(3.0, 2.0)).norm() <= 0.75 &&
                      std::abs(q.cur_left.x() - q.cur_right.x() - kDisparity) <= 0.5 &&
                      std::abs(q.prev_left.x() - q.prev_right.x() - kDisparity) <= 0.5;
      good += ok ? 1 : 0;
    }
    EXPECT_GE(good, static_cast<int>(f.quads.size()) * 9 / 10) << "frame " << k;
    for (std::size_t i = 1; i < f.quads.size(); ++i) EXPECT_LT(f.quads[i - 1].id, f.quads[i].id);
  }
}

INSTANTIATE_TEST_SUITE_P(StereoFrontend, TemporalModes, ::testing::Values(TemporalMode::Dense, TemporalMode::Corners));

TEST(StereoFrontend, DeterministicAndIndependentOfChunking) {
  FrontendConfig cfg;
  const StreamRun a = run_frames(2, cfg);
  const StreamRun b = run_frames(2, cfg, 997);
  ASSERT_EQ(a.frames.size(), b.frames.size());
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    ASSERT_EQ(a.frames[k].quads.size(), b.frames[k].quads.size());
    for (std::size_t i = 0; i < a.frames[k].quads.size(); ++i) {
      EXPECT_EQ(a.frames[k].quads[i].cur_left, b.frames[k].quads[i].cur_left);
      EXPECT_EQ(a.frames[k].quads[i].prev_right, b.frames[k].quads[i].prev_right);
      EXPECT_EQ(a.frames[k].quads[i].id, b.frames[k].quads[i].id);
    }
  }
}

TEST(StereoFrontend, BucketingCapsFeaturesPerBucket) {
  FrontendConfig cfg;
  cfg.features.bucket_size_px = 40;
  cfg.features.max_per_bucket = 2;
  const StreamRun run = run_frames(1, cfg);
  // 160 x 120 in 40 px buckets: 4 x 3 buckets, at most 2 each.
  EXPECT_LE(run.first_features, 24u);
  EXPECT_GT(run.first_features, 12u);
}

TEST(StereoFrontend, CornerBufferIsCapped) {
  FrontendConfig cfg;
  cfg.features.max_buffered_corners = 40;
  const StreamRun run = run_frames(1, cfg);  // run_frames checks the cap after every frame
  EXPECT_GT(run.frames[0].stats.corners_left, 0u);
  EXPECT_LE(run.frames[0].stats.corners_left, 40u);
}

// Deferred reference matching: calling finish_reference() right after each make_frame (as the
// pipeline does) or leaving it to the next process() / make_frame gives the same frames.
TEST(StereoFrontend, DeferredReferenceDoesNotDependOnWhenItIsFinished) {
  FrontendConfig cfg;
  const StereoRig rig = test_rig();
  StereoFrontend eager(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  StereoFrontend lazy(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  for (int k = 0; k < 3; ++k) {
    const std::vector<FrameResult> frames = feed_frame(k, {&eager, &lazy});
    const std::uint32_t reference_stereo = eager.finish_reference();
    EXPECT_GT(reference_stereo, 20u);
    EXPECT_EQ(eager.finish_reference(), reference_stereo);  // once only
    // The frame's corners are kept for the deferred selection, then dropped (no later frame selects them).
    EXPECT_GT(lazy.buffered_corners(CameraId::Left), 0u);
    EXPECT_EQ(eager.buffered_corners(CameraId::Left), 0u);
    ASSERT_EQ(frames[0].quads.size(), frames[1].quads.size()) << k;
    for (std::size_t i = 0; i < frames[0].quads.size(); ++i) {
      EXPECT_EQ(frames[0].quads[i].cur_left, frames[1].quads[i].cur_left);
      EXPECT_EQ(frames[0].quads[i].cur_right, frames[1].quads[i].cur_right);
      EXPECT_EQ(frames[0].quads[i].prev_right, frames[1].quads[i].prev_right);
    }
    if (k > 0) {
      EXPECT_GT(frames[0].quads.size(), 10u);
      EXPECT_EQ(frames[0].stats.tracked_stereo_matches, frames[1].stats.tracked_stereo_matches);
      EXPECT_GE(frames[0].stats.tracked_stereo_matches, frames[0].quads.size());
    }
  }
}

// Without left corner detection the maps evolve exactly as with it (the corners found once it is
// back on are the same) and no corner is kept meanwhile.
TEST(StereoFrontend, LeftCornerDetectionOffKeepsTheMapsAndNoCorners) {
  FrontendConfig cfg;
  const StereoRig rig = test_rig();
  StereoFrontend always(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  StereoFrontend toggled(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  for (int k = 0; k < 3; ++k) {
    toggled.set_left_corner_detection(k != 1);
    const std::vector<FrameResult> frames = feed_frame(k, {&always, &toggled});
    EXPECT_GT(frames[0].stats.corners_left, 50u);
    EXPECT_EQ(frames[1].stats.corners_left, k == 1 ? 0u : frames[0].stats.corners_left) << k;
    const ArcStarDetector& a = always.maps(CameraId::Left);
    const ArcStarDetector& b = toggled.maps(CameraId::Left);
    for (int y = 0; y < kH; ++y) {
      for (int x = 0; x < kW; ++x) {
        const auto i = static_cast<std::size_t>(y * kW + x);
        ASSERT_EQ(a.t_latest(i), b.t_latest(i)) << "pixel " << x << "," << y << ", frame " << k;
        for (const bool positive : {false, true}) ASSERT_EQ(a.t_ref(x, y, positive), b.t_ref(x, y, positive));
      }
    }
    if (k != 1) {
      always.finish_reference();
      toggled.finish_reference();
      EXPECT_EQ(always.current_left_features().size(), toggled.current_left_features().size()) << k;
    } else {
      always.retain_reference();
      toggled.retain_reference();
    }
  }
}

// Keyframe-style tracking: after retain_reference() the next frame is matched against the older
// reference, so its quads span two frames of motion.
TEST(StereoFrontend, RetainedReferenceSpansTwoFrames) {
  FrontendConfig cfg;
  cfg.temporal.search_radius_px = 12.0;  // no prediction: the two-frame shift (6, 4) must be in range
  const StereoRig rig = test_rig();
  StereoFrontend fe(rig, lut_of(rig, true), lut_of(rig, false), cfg);
  std::vector<FrameResult> frames;
  for (int k = 0; k < 3; ++k) {
    frames.push_back(std::move(feed_frame(k, {&fe}).front()));
    if (k == 0) {
      EXPECT_FALSE(fe.retain_reference());  // nothing to keep yet
    }
    if (k == 1) {
      EXPECT_TRUE(fe.retain_reference());
      EXPECT_EQ(fe.buffered_corners(CameraId::Left), 0u);  // the dropped frame's corners go with it
    }
  }
  const auto& quads = frames[2].quads;
  ASSERT_GT(quads.size(), 10u);
  int two_frames = 0;
  for (const QuadMatch& q : quads) {
    const Vec2 flow = q.cur_left - q.prev_left;
    if (std::abs(flow.x() - 6.0) <= 0.75 && std::abs(flow.y() - 4.0) <= 0.75) ++two_frames;
  }
  EXPECT_GE(two_frames, static_cast<int>(quads.size()) * 8 / 10);
}

}  // namespace
}  // namespace esvo::frontend
