// The simulator's MVSEC / DSEC writers and the io readers test each other: whatever the writers put in
// a sequence directory, open_sequence gives back (events, rig, maps, reference).
#include <gtest/gtest.h>

#include "esvo/common/rng.hpp"
#include "esvo/io/reference.hpp"
#include "esvo/io/sequence.hpp"
#include "esvo/sim/writers.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace esvo::io {
namespace {

EventChunk random_events(std::uint64_t seed, std::size_t n, std::int64_t t0, SensorSize s) {
  Rng rng = Rng::derive(seed, "io_sim_roundtrip");
  EventChunk e;
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    t += rng.uniform_index(3);
    e.push_back({t, static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(s.width_px))),
                 static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(s.height_px))),
                 static_cast<std::int8_t>(rng.uniform_index(2) ? 1 : -1)});
  }
  return e;
}

EventChunk shifted(EventChunk e, std::int64_t dt) {
  for (auto& t : e.t_us) t += dt;
  return e;
}

void expect_rig_near(const StereoRig& a, const StereoRig& b) {
  EXPECT_EQ(a.left.size(), b.left.size());
  EXPECT_EQ(a.left.distortion(), b.left.distortion());
  EXPECT_NEAR(a.left.intrinsics().fx, b.left.intrinsics().fx, 1e-9);
  EXPECT_NEAR(a.right.intrinsics().cy, b.right.intrinsics().cy, 1e-9);
  EXPECT_NEAR(a.K_rect.fx, b.K_rect.fx, 1e-9);
  EXPECT_NEAR(a.K_rect.cx, b.K_rect.cx, 1e-9);
  EXPECT_NEAR(a.baseline_m, b.baseline_m, 1e-9);
  EXPECT_LT((a.T_right_left.matrix() - b.T_right_left.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.R_rect_left.matrix() - b.R_rect_left.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((a.R_rect_right.matrix() - b.R_rect_right.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

class SimRoundTrip : public ::testing::TestWithParam<sim::RigKind> {};

TEST_P(SimRoundTrip, OpenSequenceReadsWhatTheWritersWrote) {
  const bool dsec = GetParam() == sim::RigKind::Dsec;
  if (dsec && !test::h5::blosc_available()) GTEST_SKIP() << "no Blosc plugin";
  test::TempDir dir("esvo_io_simrt");
  sim::RigOptions ro;
  ro.kind = GetParam();
  const sim::RigCalibration rig = sim::make_rig(ro);
  const SensorSize s = rig.rig.left.size();
  const EventChunk l1 = random_events(1, 4000, 0, s), l2 = random_events(2, 3000, l1.t_us.back() + 1, s);
  const EventChunk r1 = random_events(3, 3500, 5, s), r2 = random_events(4, 2500, r1.t_us.back() + 1, s);
  const std::int64_t duration_us = std::max(l2.t_us.back(), r2.t_us.back()) + 1;
  std::unique_ptr<sim::SequenceWriter> w =
      dsec ? sim::make_dsec_writer(dir.path(), rig, duration_us) : sim::make_mvsec_writer(dir.path(), "rt", rig);
  w->write(l1, r1);
  w->write(l2, r2);
  std::vector<std::int64_t> gt_t;
  std::vector<SE3> gt_poses;
  for (int i = 0; i < 5; ++i) {
    gt_t.push_back(1000 * i);  // µs from the sequence start, like the events
    Vec6 xi;
    xi << 0.1 * i, 0.0, 0.02 * i, 0.01 * i, 0.0, 0.0;
    gt_poses.push_back(SE3::exp(xi));
  }
  w->finish(gt_t, gt_poses);
  const std::int64_t t0 = w->time_origin_us();

  InputConfig cfg;
  cfg.path = dir.path().string();
  cfg.rectification = RectificationSource::Maps;
  OpenedSequence seq = open_sequence(cfg);
  EXPECT_EQ(seq.kind, dsec ? DatasetKind::Dsec : DatasetKind::Mvsec);
  expect_rig_near(seq.rig, rig.rig);
  StereoEventChunk c;
  ASSERT_TRUE(seq.source->read(seq.window, &c));
  EventChunk want_l = shifted(l1, t0), want_r = shifted(r1, t0);
  want_l.append(shifted(l2, t0), 0, l2.size());
  want_r.append(shifted(r2, t0), 0, r2.size());
  EXPECT_EQ(c.left, want_l);
  EXPECT_EQ(c.right, want_r);
  // The official-style maps agree with the rig's own rectification.
  ASSERT_TRUE(seq.left_map.has_value());
  const RectificationLut lut(rig.rig.left, rig.rig.R_rect_left, rig.rig.K_rect, rig.rig.rect_size);
  for (int y = 0; y < s.height_px; y += 37) {
    for (int x = 0; x < s.width_px; x += 41) {
      EXPECT_NEAR(seq.left_map->raw_to_rect_x(x, y), lut.raw_to_rect_x(x, y), 1e-3) << x << "," << y;
    }
  }
  if (!dsec) {
    const Trajectory gt = load_mvsec_gt(dir / "rt_gt.hdf5");
    ASSERT_EQ(gt.size(), gt_t.size());
    for (std::size_t i = 0; i < gt.size(); ++i) {
      EXPECT_EQ(gt.t_ns[i], (t0 + gt_t[i]) * 1000);
      EXPECT_LT((gt.poses[i].matrix() - gt_poses[i].matrix()).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Layouts, SimRoundTrip, ::testing::Values(sim::RigKind::Mvsec, sim::RigKind::Dsec),
                         [](const auto& p) { return p.param == sim::RigKind::Mvsec ? "Mvsec" : "Dsec"; });

}  // namespace
}  // namespace esvo::io
