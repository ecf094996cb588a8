// MVSEC and DSEC event readers on files written in the exact layouts by tests/support/h5_fixtures:
// window edges, duplicates, first/last event, empty windows, schedule independence, chunk sizes.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <functional>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/io/hdf5_events.hpp"
#include "support/h5_fixtures.hpp"
#include "support/temp_dir.hpp"

namespace esvo::io {
namespace {

using ::testing::HasSubstr;

constexpr std::int64_t kMvsecT0 = 1'504'645'177'500'000;  // µs, indoor_flying1-like Unix time
constexpr std::int64_t kDsecOffset = 36'470'000'000;      // µs, DSEC clock

// Sorted random events with many duplicate timestamps (steps 0..3 µs, some long gaps).
EventChunk random_events(std::uint64_t seed, std::size_t n, std::int64_t t0, SensorSize s) {
  Rng rng = Rng::derive(seed, "io_test_events");
  EventChunk e;
  std::int64_t t = t0;
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t r = rng.uniform_index(100);
    t += r < 40 ? 0 : (r < 97 ? static_cast<std::int64_t>(rng.uniform_index(4)) : 3000 + rng.uniform_index(20000));
    e.push_back({t, static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(s.width_px))),
                 static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(s.height_px))),
                 static_cast<std::int8_t>(rng.uniform_index(2) ? 1 : -1)});
  }
  return e;
}

EventChunk slice(const EventChunk& all, const TimeWindow& w) {
  EventChunk out;
  for (std::size_t i = 0; i < all.size(); ++i) {
    if (w.contains(all.t_us[i])) out.push_back(all[i]);
  }
  return out;
}

struct Fixture {
  EventChunk left, right;
  std::function<std::unique_ptr<StereoEventSource>(std::optional<TimeWindow>, std::size_t block_rows)> open;
};

enum class Kind { Mvsec, Dsec };

class ReaderTest : public ::testing::TestWithParam<Kind> {
 protected:
  void SetUp() override {
    const bool dsec = GetParam() == Kind::Dsec;
    const SensorSize s = dsec ? kDsecSensor : kMvsecSensor;
    const std::int64_t t0 = dsec ? kDsecOffset + 1234 : kMvsecT0;
    f_.left = random_events(1, 6000, t0, s);
    f_.right = random_events(2, 5000, t0 + 700, s);
    if (dsec) {
      const auto l = dir_ / "left.h5";
      const auto r = dir_ / "right.h5";
      test::h5::DsecLayout layout;
      layout.t_offset_us = kDsecOffset;
      layout.chunk_rows = 1000;
      test::h5::write_dsec_events(l, f_.left, layout);
      test::h5::write_dsec_events(r, f_.right, layout);
      f_.open = [l, r](std::optional<TimeWindow> sel, std::size_t block) {
        DsecEventsOptions o;
        o.left_file = l;
        o.right_file = r;
        o.selection = sel;
        o.block_rows = block;
        return open_dsec_events(o);
      };
    } else {
      const auto p = dir_ / "seq_data.hdf5";
      test::h5::write_mvsec_data(p, test::h5::mvsec_rows(f_.left), test::h5::mvsec_rows(f_.right));
      f_.open = [p](std::optional<TimeWindow> sel, std::size_t block) {
        MvsecEventsOptions o;
        o.file = p;
        o.selection = sel;
        o.block_rows = block;
        return open_mvsec_events(o);
      };
    }
  }
  test::TempDir dir_{"esvo_io_reader"};
  Fixture f_;
};

TEST_P(ReaderTest, FullReadEqualsTheWrittenEvents) {
  auto src = f_.open(std::nullopt, 1 << 16);
  const SequenceInfo& info = src->info();
  EXPECT_EQ(info.span.begin_us, std::min(f_.left.t_us.front(), f_.right.t_us.front()));
  EXPECT_EQ(info.span.end_us, std::max(f_.left.t_us.back(), f_.right.t_us.back()) + 1);
  EXPECT_EQ(info.num_left, f_.left.size());
  EXPECT_EQ(info.num_right, f_.right.size());
  StereoEventChunk c;
  ASSERT_TRUE(src->read(info.span, &c));
  EXPECT_EQ(c.left, f_.left);  // includes the first and the last event of each camera
  EXPECT_EQ(c.right, f_.right);
  EXPECT_FALSE(src->read({info.span.end_us, info.span.end_us + 10}, &c));
  EXPECT_TRUE(c.left.empty());
}

TEST_P(ReaderTest, EdgeExactlyOnADuplicatedTimestampGoesToTheLaterWindow) {
  // Find a timestamp shared by several left events.
  std::int64_t dup = 0;
  for (std::size_t i = 1; i + 1 < f_.left.size(); ++i) {
    if (f_.left.t_us[i] == f_.left.t_us[i + 1] && f_.left.t_us[i - 1] < f_.left.t_us[i]) {
      dup = f_.left.t_us[i];
      break;
    }
  }
  ASSERT_NE(dup, 0);
  auto src = f_.open(std::nullopt, 64);
  StereoEventChunk a, b;
  ASSERT_TRUE(src->read({src->info().span.begin_us, dup}, &a));
  for (auto t : a.left.t_us) EXPECT_LT(t, dup);
  ASSERT_TRUE(src->read({dup, dup + 1}, &b));
  EXPECT_EQ(b.left, slice(f_.left, {dup, dup + 1}));
  EXPECT_GE(b.left.size(), 2U);
  for (auto t : b.left.t_us) EXPECT_EQ(t, dup);
}

TEST_P(ReaderTest, EmptyWindowsAndWindowsBetweenEvents) {
  auto src = f_.open(std::nullopt, 100);
  StereoEventChunk c;
  const std::int64_t t = f_.left.t_us[10];
  ASSERT_TRUE(src->read({t, t}, &c));  // zero length
  EXPECT_TRUE(c.left.empty());
  EXPECT_TRUE(c.right.empty());
  // A gap with no event: find two consecutive left times more than 2 µs apart.
  std::size_t i = 11;
  while (f_.left.t_us[i + 1] - f_.left.t_us[i] < 3) ++i;
  ASSERT_TRUE(src->read({f_.left.t_us[i] + 1, f_.left.t_us[i] + 2}, &c));
  EXPECT_EQ(c.left, slice(f_.left, {f_.left.t_us[i] + 1, f_.left.t_us[i] + 2}));
  EXPECT_TRUE(c.left.empty());
}

TEST_P(ReaderTest, RandomSchedulesConcatenateToTheFullRead) {
  for (std::uint64_t trial = 0; trial < 6; ++trial) {
    Rng rng = Rng::derive(7, "schedule", trial);
    const std::size_t block = 1 + rng.uniform_index(3000);
    auto src = f_.open(std::nullopt, block);
    const TimeWindow span = src->info().span;
    EventChunk all_l, all_r;
    std::int64_t t = span.begin_us - static_cast<std::int64_t>(rng.uniform_index(50));
    StereoEventChunk c;
    while (t < span.end_us) {
      std::int64_t end = 0;
      const auto r = rng.uniform_index(4);
      if (r == 0) {
        end = t;            // empty window
      } else if (r == 1) {  // ends exactly on an event timestamp
        end = std::max(t, f_.left.t_us[rng.uniform_index(static_cast<std::uint32_t>(f_.left.size()))]);
      } else {
        end = t + 1 + static_cast<std::int64_t>(rng.uniform_index(r == 2 ? 50 : 200000));
      }
      src->read({t, end}, &c);
      all_l.append(c.left, 0, c.left.size());
      all_r.append(c.right, 0, c.right.size());
      t = end;
    }
    EXPECT_EQ(all_l, f_.left) << "trial " << trial << " block " << block;
    EXPECT_EQ(all_r, f_.right) << "trial " << trial << " block " << block;
  }
}

TEST_P(ReaderTest, ChunkSizes1ms7ms50msGiveIdenticalStreams) {
  std::vector<EventChunk> streams;
  for (std::int64_t chunk_us : {1000, 7000, 50000}) {
    auto src = f_.open(std::nullopt, 4096);
    ChunkCursor cursor(*src, chunk_us, src->info().span);
    StereoEventChunk c;
    EventChunk l, r;
    while (cursor.next(&c)) {
      for (auto t : c.left.t_us) ASSERT_TRUE(c.window.contains(t));
      l.append(c.left, 0, c.left.size());
      r.append(c.right, 0, c.right.size());
    }
    EXPECT_EQ(r, f_.right);
    streams.push_back(std::move(l));
  }
  EXPECT_EQ(streams[0], streams[1]);
  EXPECT_EQ(streams[1], streams[2]);
  EXPECT_EQ(streams[0], f_.left);
}

TEST_P(ReaderTest, SelectionRestrictsTheSpanAndSeeks) {
  const std::int64_t b = f_.left.t_us[2500];
  const std::int64_t e = f_.left.t_us[4000];
  auto src = f_.open(TimeWindow{b, e}, 512);
  EXPECT_EQ(src->info().span, (TimeWindow{b, e}));
  EXPECT_EQ(src->info().num_left, slice(f_.left, {b, e}).size());
  StereoEventChunk c;
  ASSERT_TRUE(src->read({0, std::numeric_limits<std::int64_t>::max() / 2}, &c));
  EXPECT_EQ(c.left, slice(f_.left, {b, e}));
  EXPECT_EQ(c.right, slice(f_.right, {b, e}));
  // A selection outside the events: empty span, nothing to read.
  auto none = f_.open(TimeWindow{e + 100'000'000, e + 200'000'000}, 512);
  EXPECT_TRUE(none->info().span.empty());
  EXPECT_FALSE(none->read({e + 100'000'000, e + 200'000'000}, &c));
}

TEST_P(ReaderTest, WindowsMustIncrease) {
  auto src = f_.open(std::nullopt, 512);
  StereoEventChunk c;
  const std::int64_t t = src->info().span.begin_us;
  src->read({t + 100, t + 200}, &c);
  EXPECT_THROW(src->read({t, t + 50}, &c), Error);
}

INSTANTIATE_TEST_SUITE_P(Layouts, ReaderTest, ::testing::Values(Kind::Mvsec, Kind::Dsec),
                         [](const auto& p) { return p.param == Kind::Mvsec ? "Mvsec" : "Dsec"; });

TEST(MvsecReader, PolarityZeroOneAndMinusOnePlusOne) {
  test::TempDir dir("esvo_io_pol");
  const auto p = dir / "p_data.hdf5";
  test::h5::write_mvsec_data(p, {{1, 2, 10.0, 0.0}, {3, 4, 10.000001, 1.0}, {5, 6, 10.000002, -1.0}},
                             {{1, 1, 10.0, 1.0}});
  MvsecEventsOptions o;
  o.file = p;
  auto src = open_mvsec_events(o);
  StereoEventChunk c;
  ASSERT_TRUE(src->read(src->info().span, &c));
  ASSERT_EQ(c.left.size(), 3U);
  EXPECT_EQ(c.left.polarity, (std::vector<std::int8_t>{-1, 1, -1}));
  EXPECT_EQ(c.left.t_us, (std::vector<std::int64_t>{10'000'000, 10'000'001, 10'000'002}));
  EXPECT_EQ(c.left.x, (std::vector<std::uint16_t>{1, 3, 5}));
}

TEST(MvsecReader, TimestampsAreRoundedToNearestMicrosecond) {
  test::TempDir dir("esvo_io_round");
  const auto p = dir / "r_data.hdf5";
  // 1504645177.5000002 s rounds down, .5000008 up (float64 resolution here is ~0.24 µs).
  test::h5::write_mvsec_data(p, {{0, 0, 1504645177.5000002, 1}, {0, 0, 1504645177.5000008, 1}}, {});
  MvsecEventsOptions o;
  o.file = p;
  auto src = open_mvsec_events(o);
  StereoEventChunk c;
  ASSERT_TRUE(src->read(src->info().span, &c));
  EXPECT_EQ(c.left.t_us, (std::vector<std::int64_t>{1504645177500000, 1504645177500001}));
  EXPECT_TRUE(c.right.empty());
}

TEST(DsecReader, WorksWithoutMsToIdxAndTOffset) {
  test::TempDir dir("esvo_io_dsec_min");
  EventChunk e = random_events(3, 3000, 5000, kDsecSensor);
  test::h5::DsecLayout layout;
  layout.write_ms_to_idx = false;
  layout.write_t_offset = false;
  test::h5::write_dsec_events(dir / "l.h5", e, layout);
  test::h5::write_dsec_events(dir / "r.h5", e, layout);
  const TimeWindow sel{e.t_us[1000], e.t_us[2000]};
  DsecEventsOptions o;
  o.left_file = dir / "l.h5";
  o.right_file = dir / "r.h5";
  o.selection = sel;
  auto src = open_dsec_events(o);
  StereoEventChunk c;
  ASSERT_TRUE(src->read(sel, &c));
  EXPECT_EQ(c.left, slice(e, sel));
}

}  // namespace
}  // namespace esvo::io
