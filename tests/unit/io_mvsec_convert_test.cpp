// The MVSEC row conversion at every ISA level equals its plain C++ twin bit for bit (and std::llround),
// including halves, negative times and the first bad row of a block.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/io/mvsec_convert.hpp"
#include "support/lanes_isa.hpp"

namespace esvo::io {
namespace {

constexpr SensorSize kSensor{346, 260};

struct Converted {
  std::size_t stop = 0;
  std::vector<std::int64_t> t;
  std::vector<std::uint16_t> x, y;
  std::vector<std::int8_t> p;
  bool operator==(const Converted&) const = default;
};

// twin = true: the plain C++ conversion; false: convert_mvsec_rows at the test's ISA level.
Converted convert(const std::vector<double>& rows, bool twin) {
  const std::size_t n = rows.size() / 4;
  Converted c;
  c.t.assign(n, 0);
  c.x.assign(n, 0);
  c.y.assign(n, 0);
  c.p.assign(n, 0);
  c.stop = twin ? detail::convert_mvsec_rows_scalar(rows.data(), 0, n, kSensor.width_px, kSensor.height_px, c.t.data(),
                                                    c.x.data(), c.y.data(), c.p.data())
                : detail::convert_mvsec_rows(rows.data(), n, kSensor, c.t.data(), c.x.data(), c.y.data(), c.p.data());
  return c;
}

std::vector<double> random_rows(Rng& rng, std::size_t n) {
  std::vector<double> rows;
  const double base = 1504645177.0 + rng.uniform_index(1000);
  for (std::size_t i = 0; i < n; ++i) {
    rows.push_back(rng.uniform_index(kSensor.width_px));
    rows.push_back(rng.uniform_index(kSensor.height_px));
    double t = base + rng.uniform01() * 10.0;
    switch (rng.uniform_index(6)) {
      case 0:
        t = std::round(t * 1e6) / 1e6 + 0.5e-6;
        break;  // near a half microsecond
      case 1:
        t = -t;
        break;
      case 2:
        t = (static_cast<double>(rng.uniform_index(1u << 20)) + 0.5) / 1e6;
        break;  // small, exact halves
      default:
        break;
    }
    rows.push_back(t);
    const double polarities[] = {-1.0, 1.0, 0.0, 0.5, -0.0};
    rows.push_back(polarities[rng.uniform_index(5)]);
  }
  return rows;
}

class MvsecConvert : public test::IsaTest {};
ESVO_INSTANTIATE_ISA_TESTS(MvsecConvert);

TEST_P(MvsecConvert, EqualsItsTwinAndLlround) {
  Rng rng(31);
  for (int trial = 0; trial < 50; ++trial) {
    const std::size_t n = 1 + rng.uniform_index(3000);
    const std::vector<double> rows = random_rows(rng, n);
    const Converted s = convert(rows, true);
    const Converted v = convert(rows, false);
    ASSERT_EQ(s.stop, n);
    ASSERT_TRUE(s == v) << "trial " << trial;
    for (std::size_t i = 0; i < n; ++i) {
      ASSERT_EQ(s.t[i], std::llround(rows[4 * i + 2] * 1e6)) << i;
      ASSERT_EQ(s.p[i], rows[4 * i + 3] > 0.0 ? 1 : -1) << i;
    }
  }
}

TEST_P(MvsecConvert, StopsAtTheFirstBadRowAsItsTwin) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  Rng rng(32);
  const std::vector<std::vector<double>> bad_rows = {
      {346.0, 0.0, 1.0, 1.0}, {-1.0, 0.0, 1.0, 1.0}, {0.0, 260.0, 1.0, 1.0},  {0.0, -0.5, 1.0, 1.0},
      {3.5, 0.0, 1.0, 1.0},   {0.0, 7.25, 1.0, 1.0}, {nan, 0.0, 1.0, 1.0},    {0.0, 0.0, nan, 1.0},
      {0.0, 0.0, 1.0, nan},   {0.0, 0.0, inf, 1.0},  {0.0, 0.0, 9.0e12, 1.0}, {0.0, 0.0, -9.5e12, 1.0}};
  for (const auto& bad : bad_rows) {
    for (const std::size_t at : {std::size_t{0}, std::size_t{5}, std::size_t{8}, std::size_t{37}, std::size_t{63}}) {
      std::vector<double> rows = random_rows(rng, 64);
      for (int j = 0; j < 4; ++j) rows[4 * at + static_cast<std::size_t>(j)] = bad[static_cast<std::size_t>(j)];
      const Converted s = convert(rows, true);
      const Converted v = convert(rows, false);
      EXPECT_EQ(s.stop, at);
      EXPECT_EQ(v.stop, at);
      for (std::size_t i = 0; i < at; ++i) {
        ASSERT_EQ(s.t[i], v.t[i]);
        ASSERT_EQ(s.x[i], v.x[i]);
        ASSERT_EQ(s.y[i], v.y[i]);
        ASSERT_EQ(s.p[i], v.p[i]);
      }
    }
  }
}

}  // namespace
}  // namespace esvo::io
