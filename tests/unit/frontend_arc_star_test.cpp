// Arc*: the rules of the README's Arc* description on constructed maps, and the reference counts on the
// real ECD snippets through `esvo-cli corners`.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/common/rng.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "support/cli_runner.hpp"
#include "support/temp_dir.hpp"
#include "support/test_data.hpp"

namespace esvo::frontend {
namespace {

constexpr std::int64_t kKappa = 50'000;

// Feeds one event per (dx, dy) of `pattern` around (cx, cy), 1 tick apart, starting at t0.
std::int64_t feed_pattern(ArcStarDetector& d, int cx, int cy, std::int64_t t0,
                          const std::vector<std::array<int, 2>>& pattern, bool positive = true) {
  std::int64_t t = t0;
  for (const auto& o : pattern) d.process(t++, cx + o[0], cy + o[1], positive);
  return t;
}

// Every pixel within radius 5 of the centre (centre excluded) that satisfies `inside`.
template <class F>
std::vector<std::array<int, 2>> disc(F inside) {
  std::vector<std::array<int, 2>> out;
  for (int dy = -5; dy <= 5; ++dy) {
    for (int dx = -5; dx <= 5; ++dx) {
      if ((dx != 0 || dy != 0) && dx * dx + dy * dy <= 25 && inside(dx, dy)) out.push_back({dx, dy});
    }
  }
  return out;
}

const auto kQuadrant = disc([](int dx, int dy) { return dx >= 0 && dy >= 0; });
const auto kHalfPlane = disc([](int dx, int /*dy*/) { return dx >= 0; });

TEST(ArcStar, LCornerFires) {
  ArcStarDetector d({40, 30}, kKappa);
  const std::int64_t t = feed_pattern(d, 20, 15, 1000, kQuadrant);
  EXPECT_TRUE(d.process(t, 20, 15, true));
}

// An edge that swept over the disc: pixel (dx, dy) was hit at t0 + 10 * (distance swept), i.e. the
// newest values lie along the line through the centre. Fed in time order.
std::int64_t feed_sweep(ArcStarDetector& d, int cx, int cy, std::int64_t t0, int dir_x, int dir_y) {
  struct Hit {
    std::int64_t t;
    int dx, dy;
  };
  std::vector<Hit> hits;
  for (int dy = -5; dy <= 5; ++dy) {
    for (int dx = -5; dx <= 5; ++dx) {
      const int along = dx * dir_x + dy * dir_y;  // <= 0: already swept
      if ((dx == 0 && dy == 0) || dx * dx + dy * dy > 25 || along > 0) continue;
      hits.push_back({t0 + 10 * (along + 10), dx, dy});
    }
  }
  std::stable_sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
  for (const Hit& h : hits) d.process(h.t, cx + h.dx, cy + h.dy, true);
  return hits.back().t + 1;
}

TEST(ArcStar, StraightEdgeDoesNotFire) {
  for (const auto& dir : std::vector<std::array<int, 2>>{{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
    ArcStarDetector d({40, 30}, kKappa);
    const std::int64_t t = feed_sweep(d, 20, 15, 1000, dir[0], dir[1]);
    EXPECT_FALSE(d.process(t, 20, 15, true)) << dir[0] << "," << dir[1];
  }
}

TEST(ArcStar, SweptCornerFires) {
  // The corner of a square that moved diagonally: swept where both dx <= 0 and dy <= 0 (a quadrant),
  // newest along its two edges.
  ArcStarDetector d({40, 30}, kKappa);
  std::int64_t t = 1000;
  for (int dy = -5; dy <= 0; ++dy) {
    for (int dx = -5; dx <= 0; ++dx) {
      if ((dx != 0 || dy != 0) && dx * dx + dy * dy <= 25)
        d.process(t + 10 * (std::max(dx, dy) + 10), 20 + dx, 15 + dy, true);
    }
  }
  EXPECT_TRUE(d.process(t + 1000, 20, 15, true));
}

TEST(ArcStar, IsolatedPixelDoesNotFire) {
  ArcStarDetector d({40, 30}, kKappa);
  EXPECT_FALSE(d.process(1000, 20, 15, true));
  EXPECT_FALSE(d.process(2000, 10, 10, false));
}

TEST(ArcStar, OtherPolarityPatternIsIgnored) {
  // The circles read the event's own polarity only.
  ArcStarDetector d({40, 30}, kKappa);
  const std::int64_t t = feed_pattern(d, 20, 15, 1000, kQuadrant, /*positive=*/false);
  EXPECT_FALSE(d.process(t, 20, 15, true));
}

TEST(ArcStar, FilterSuppressesBurst) {
  ArcStarDetector d({40, 30}, kKappa);
  std::int64_t t = feed_pattern(d, 20, 15, 1000, kQuadrant);
  ASSERT_TRUE(d.process(t, 20, 15, true));
  const std::int64_t t_first = t;
  // A burst at the same pixel and polarity within kappa: never a corner, t_ref keeps the first event.
  for (int i = 1; i <= 10; ++i) {
    EXPECT_FALSE(d.process(t_first + i * 1000, 20, 15, true)) << i;
    EXPECT_EQ(d.t_ref(20, 15, true), t_first);
    EXPECT_EQ(d.t_last(20, 15, true), t_first + i * 1000);
  }
  // kappa after the LAST event of the burst (t_last moves with every event): exactly kappa is still
  // filtered, one tick more passes.
  const std::int64_t last = t_first + 10 * 1000;
  EXPECT_FALSE(d.process(last + kKappa, 20, 15, true));
  EXPECT_EQ(d.t_ref(20, 15, true), t_first);
  const std::int64_t after = last + 2 * kKappa + 1;
  d.process(after, 20, 15, true);
  EXPECT_EQ(d.t_ref(20, 15, true), after);
}

TEST(ArcStar, PolarityChangePassesFilter) {
  ArcStarDetector d({40, 30}, kKappa);
  d.process(1000, 20, 15, true);
  d.process(1100, 20, 15, false);  // other polarity newer
  d.process(1200, 20, 15, true);   // within kappa, but t_last[other] > t_last[mine]
  EXPECT_EQ(d.t_ref(20, 15, true), 1200);
}

TEST(ArcStar, BorderPixelsNeverFire) {
  // The same L pattern fires 4 px from the border and not 3 px from it, on every side.
  const int w = 30, h = 24;
  struct Case {
    int x, y;
    bool fires;
  };
  // Quadrant rotated per side so that the pattern stays inside the sensor.
  const std::vector<Case> cases = {{4, 12, true}, {3, 12, false}, {w - 5, 12, true}, {w - 4, 12, false},
                                   {15, 4, true}, {15, 3, false}, {15, h - 5, true}, {15, h - 4, false}};
  for (const Case& c : cases) {
    ArcStarDetector d({w, h}, kKappa);
    const int sx = c.x < w / 2 ? 1 : -1;
    const int sy = c.y < h / 2 ? 1 : -1;
    auto pattern = disc([&](int dx, int dy) {
      return dx * sx >= 0 && dy * sy >= 0 && c.x + dx >= 0 && c.x + dx < w && c.y + dy >= 0 && c.y + dy < h;
    });
    const std::int64_t t = feed_pattern(d, c.x, c.y, 1000, pattern);
    EXPECT_EQ(d.process(t, c.x, c.y, true), c.fires) << c.x << "," << c.y;
  }
  // Random events on a small sensor: corners exist, none within 4 px of the border.
  ArcStarDetector d({20, 16}, 10);
  Rng rng(7);
  int inner = 0;
  for (int i = 0; i < 200'000; ++i) {
    const int x = static_cast<int>(rng.uniform_index(20));
    const int y = static_cast<int>(rng.uniform_index(16));
    if (d.process(i, x, y, rng.uniform_index(2) == 1)) {
      ASSERT_TRUE(x >= 4 && x < 16 && y >= 4 && y < 12) << x << "," << y;
      ++inner;
    }
  }
  EXPECT_GT(inner, 10);
}

TEST(ArcStar, OutOfRangeEventThrowsDataError) {
  ArcStarDetector d({40, 30}, kKappa);
  EXPECT_THROW(d.process(1, 40, 0, true), DataError);
  EXPECT_THROW(d.process(1, 0, 30, true), DataError);
  EXPECT_THROW(d.process(1, -1, 0, true), DataError);
  EXPECT_NO_THROW(d.process(1, 39, 29, true));
}

TEST(ArcStar, LargeSensorHasNoHardCodedSize) {
  ArcStarDetector d({1280, 720}, kKappa);
  const std::int64_t t = feed_pattern(d, 1270, 710, 1000, kQuadrant);
  EXPECT_TRUE(d.process(t, 1270, 710, true));
}

TEST(ArcStar, UpdateLeavesTheMapsOfProcess) {
  // update()/update_range() (the maps without the corner test) against process()/process_range():
  // every t_last / t_ref equal and the same generation, on random events with bursts and polarity
  // changes (so that the filter both passes and blocks).
  Rng rng(5);
  const SensorSize size{24, 20};
  EventChunk chunk;
  std::int64_t t = 0;
  for (int i = 0; i < 20'000; ++i) {
    t += static_cast<std::int64_t>(rng.uniform_index(30'000));
    chunk.push_back({t, static_cast<std::uint16_t>(rng.uniform_index(24)),
                     static_cast<std::uint16_t>(rng.uniform_index(20)),
                     static_cast<std::int8_t>(rng.uniform_index(2) == 0 ? -1 : 1)});
  }
  ArcStarDetector full(size, kKappa), maps_only(size, kKappa);
  std::size_t corners = 0;
  full.process_range(chunk, 0, chunk.size(), [&](std::size_t) { ++corners; });
  maps_only.update_range(chunk, 0, chunk.size() / 2);
  for (std::size_t i = chunk.size() / 2; i < chunk.size(); ++i) {
    maps_only.update(chunk.t_us[i], chunk.x[i], chunk.y[i], chunk.polarity[i] > 0);
  }
  EXPECT_GT(corners, 0u);
  EXPECT_EQ(maps_only.generation(), full.generation());
  int ref_differs_from_last = 0;
  for (int y = 0; y < size.height_px; ++y) {
    for (int x = 0; x < size.width_px; ++x) {
      for (const bool p : {false, true}) {
        ASSERT_EQ(maps_only.t_last(x, y, p), full.t_last(x, y, p)) << x << "," << y;
        ASSERT_EQ(maps_only.t_ref(x, y, p), full.t_ref(x, y, p)) << x << "," << y;
        ref_differs_from_last += full.t_ref(x, y, p) != full.t_last(x, y, p) ? 1 : 0;
      }
    }
  }
  EXPECT_GT(ref_differs_from_last, 0);  // the filter blocked some events
  EXPECT_THROW(maps_only.update(1, 24, 0, true), DataError);
}

// A contiguous arc of `len` equal new values starting at `start` (cyclic), older values elsewhere.
template <int N>
std::array<std::int64_t, N> arc(int start, int len) {
  std::array<std::int64_t, N> v{};
  v.fill(10);
  for (int i = 0; i < len; ++i) v[static_cast<std::size_t>((start + i) % N)] = 100;
  return v;
}

TEST(ArcStar, ArcLengthBoundsAreHitExactlyAtTheirEdges) {
  for (int start = 0; start < 16; ++start) {
    for (int len = 1; len <= 15; ++len) {
      const bool expected = (len >= 3 && len <= 6) || (len >= 10 && len <= 13);
      const auto v = arc<16>(start, len);
      EXPECT_EQ((arc_passes<16, 3, 6>(v.data())), expected) << "small, start " << start << " len " << len;
    }
  }
  for (int start = 0; start < 20; ++start) {
    for (int len = 1; len <= 19; ++len) {
      const bool expected = (len >= 4 && len <= 8) || (len >= 12 && len <= 16);
      const auto v = arc<20>(start, len);
      EXPECT_EQ((arc_passes<20, 4, 8>(v.data())), expected) << "large, start " << start << " len " << len;
    }
  }
}

// The arc rule written a second way (modulo indexing, explicit tie direction), as an oracle.
bool oracle(const std::vector<std::int64_t>& v, int m, int big_m, bool ties_left) {
  const int n = static_cast<int>(v.size());
  int k = 0;
  for (int i = 1; i < n; ++i)
    if (v[static_cast<std::size_t>(i)] > v[static_cast<std::size_t>(k)]) k = i;
  auto at = [&](int i) { return v[static_cast<std::size_t>(((i % n) + n) % n)]; };
  std::int64_t seg_min = at(k);
  int l = k - 1, r = k + 1;
  std::int64_t lmin = at(l), rmin = at(r);
  int size = m;
  for (int it = 1; it < n; ++it) {
    const bool take_right = ties_left ? at(r) > at(l) : at(r) >= at(l);
    const std::int64_t val = take_right ? at(r) : at(l);
    const std::int64_t side_min = take_right ? rmin : lmin;
    if (it < m || val >= seg_min) {
      if (it >= m) size = it + 1;
      seg_min = std::min(seg_min, side_min);
    }
    if (take_right) {
      ++r;
      rmin = std::min(rmin, at(r));
    } else {
      --l;
      lmin = std::min(lmin, at(l));
    }
  }
  return size <= big_m || (size >= n - big_m && size <= n - m);
}

TEST(ArcStar, MatchesAnIndependentOracle) {
  // Random arrays with many ties. (Observed: the tie direction never changes the arc length on such
  // arrays; the traversal order, checked below, does change.)
  Rng rng(11);
  for (int trial = 0; trial < 20'000; ++trial) {
    std::vector<std::int64_t> v(16);
    for (auto& x : v) x = static_cast<std::int64_t>(rng.uniform_index(4));
    ASSERT_EQ((arc_passes<16, 3, 6>(v.data())), oracle(v, 3, 6, true)) << "trial " << trial;
    std::vector<std::int64_t> w(20);
    for (auto& x : w) x = static_cast<std::int64_t>(rng.uniform_index(6));
    ASSERT_EQ((arc_passes<20, 4, 8>(w.data())), oracle(w, 4, 8, true)) << "trial " << trial;
  }
}

TEST(ArcStar, FirstMaximumInCircleOrderAndTiesGoLeft) {
  // Two equal maxima at 3 and 9: the first (3) is the start. Its neighbours 2 and 4 tie: left first.
  std::array<std::int64_t, 16> v{};
  v.fill(0);
  v[3] = 9;
  v[9] = 9;
  v[2] = 5;
  v[4] = 5;
  v[1] = 4;
  v[5] = 4;
  std::vector<int> order;
  (void)arc_length<16, 3>(v.data(), [&](int /*it*/, int index) { order.push_back(index); });
  ASSERT_GE(order.size(), 4u);
  EXPECT_EQ(order[0], 2);  // tie 5 == 5: left
  EXPECT_EQ(order[1], 4);  // left now shows 4 < 5: right
  EXPECT_EQ(order[2], 1);  // 4 == 4 (left 1, right 5): left
  EXPECT_EQ(order[3], 5);
  // Wrap-around: the maximum at 0, neighbours 15 and 1 tie: 15 first.
  std::array<std::int64_t, 20> w{};
  w.fill(0);
  w[0] = 9;
  w[19] = 3;
  w[1] = 3;
  order.clear();
  (void)arc_length<20, 4>(w.data(), [&](int /*it*/, int index) { order.push_back(index); });
  EXPECT_EQ(order.front(), 19);
  EXPECT_EQ(order.size(), 19u);
}

// --- the reference counts on the real ECD snippets --------------------------------------------

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty() && line.back() == '\r') line.pop_back();  // the ECD files use CRLF
    out.push_back(line);
  }
  return out;
}

void expect_reference_corners(const std::string& sequence, std::size_t expected) {
  const auto input = test::data_path("ecd/" + sequence + "/events.txt");
  ASSERT_TRUE(std::filesystem::exists(input)) << input << " missing";
  test::TempDir dir;
  const auto out = dir / "corners.txt";
  const auto r =
      test::run_cli({"corners", "--quiet", "--input", input.string(), "--sensor", "240x180", "--output", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto corners = lines_of(test::slurp(out));
  EXPECT_EQ(corners.size(), expected);
  // Every corner line is an input line, byte for byte and in input order.
  const auto events = lines_of(test::slurp(input));
  std::size_t j = 0;
  for (const auto& c : corners) {
    while (j < events.size() && events[j] != c) ++j;
    ASSERT_LT(j, events.size()) << "corner line not found in input order: " << c;
    ++j;
  }
}

TEST(ArcStarReal, ShapesRotationGivesTheReference2012Corners) { expect_reference_corners("shapes_rotation", 2012); }

TEST(ArcStarReal, Poster6dofGivesTheReference665Corners) { expect_reference_corners("poster_6dof", 665); }

TEST(CornersCommand, UsageAndDataErrors) {
  test::TempDir dir;
  const auto events = dir / "ev.txt";
  {
    std::ofstream f(events);
    f << "0.000001 10 10 1\n0.000002 300 10 0\n";
  }
  const auto out = (dir / "c.txt").string();
  EXPECT_EQ(
      test::run_cli({"corners", "-q", "--input", events.string(), "--sensor", "240by180", "--output", out}).exit_code,
      2);
  const auto r = test::run_cli({"corners", "-q", "--input", events.string(), "--sensor", "240x180", "--output", out});
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("ev.txt:2"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_EQ(test::run_cli({"corners", "-q", "--input", (dir / "x.h5").string(), "--output", out}).exit_code, 3);
  EXPECT_EQ(test::run_cli({"corners", "-q", "--input", events.string(), "--camera", "right", "--sensor", "400x300",
                           "--output", out})
                .exit_code,
            2);
  EXPECT_EQ(
      test::run_cli({"corners", "-q", "--input", events.string(), "--sensor", "400x300", "--output", out}).exit_code,
      0);
  EXPECT_TRUE(std::filesystem::exists(out));
}

}  // namespace
}  // namespace esvo::frontend
