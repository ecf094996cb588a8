// The vector kernels of the time-surface memo (detail:: in time_surface.hpp) at each level (their
// twins at Isa::Scalar) against the formulas written out here: bit for bit, on random data, on rectification-like cell
// tables (runs of +1, repeats, skips and row changes as a distorted camera gives them), with invalid
// cells and row ends that are no multiple of the vector width.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "support/lanes_isa.hpp"

namespace esvo::frontend {
namespace {

class TimeSurfaceKernels : public test::IsaTest {};

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The level the kernels run at (the test's, see test::IsaTest).
std::string name() { return std::string(isa_name(active_isa())); }

// -------------------------------------------------------------------------------------------------
// bilerp_row

struct CellRow {
  std::vector<std::int32_t> cell;
  std::vector<float> fx, fy;
};

// A rectified row through a distorted raw image: raw position (x, y) = smooth functions of u with the
// given slope and curvature, floor() -> cells; fractions from the same positions.
CellRow distorted_row(int n, int rw, int rh, double x0, double slope, double y0, double tilt, double bend) {
  CellRow r;
  for (int u = 0; u < n; ++u) {
    const double t = u - n / 2.0;
    const double x = x0 + slope * u;
    const double y = y0 + tilt * u + bend * t * t;
    const double fx = std::floor(x), fy = std::floor(y);
    const bool inside = fx >= 0 && fy >= 0 && fx + 1 < rw && fy + 1 < rh;
    r.cell.push_back(inside ? static_cast<std::int32_t>(fy * rw + fx) : -1);
    r.fx.push_back(inside ? static_cast<float>(x - fx) : 0.0F);
    r.fy.push_back(inside ? static_cast<float>(y - fy) : 0.0F);
  }
  return r;
}

std::vector<float> random_tau(std::size_t size, Rng& rng) {
  std::vector<float> tau(size);
  for (float& v : tau) v = rng.uniform_index(5) == 0 ? 0.0F : static_cast<float>(rng.uniform01());
  return tau;
}

// The interpolation written out: what every path must return.
std::vector<float> bilerp_reference(const CellRow& r, const std::vector<float>& tau, int rw) {
  std::vector<float> out;
  for (std::size_t q = 0; q < r.cell.size(); ++q) {
    const std::int32_t c = r.cell[q];
    if (c < 0) {
      out.push_back(0.0F);
      continue;
    }
    const auto i = static_cast<std::size_t>(c);
    const auto w = static_cast<std::size_t>(rw);
    const float top = tau[i] + r.fx[q] * (tau[i + 1] - tau[i]);
    const float bottom = tau[i + w] + r.fx[q] * (tau[i + w + 1] - tau[i + w]);
    out.push_back(top + r.fy[q] * (bottom - top));
  }
  return out;
}

// Runs every ISA over the row (with its block plan) and counts the pixels that differ from the
// reference; `planned` receives the planned blocks per row count (index 0: gathered blocks).
int bilerp_mismatches(const CellRow& r, const std::vector<float>& tau, int rw, std::vector<int>* planned) {
  const int n = static_cast<int>(r.cell.size());
  std::vector<detail::BilerpBlock> blocks(static_cast<std::size_t>(n / detail::kBilerpBlock));
  detail::plan_bilerp_blocks(r.cell.data(), n, rw, tau.size(), blocks.data());
  for (const auto& b : blocks) ++(*planned)[b.rows];
  const std::vector<float> want = bilerp_reference(r, tau, rw);
  int mismatches = 0;
  {
    std::vector<float> got(static_cast<std::size_t>(n), -1.0F);
    detail::bilerp_row(r.cell.data(), blocks.data(), r.fx.data(), r.fy.data(), n, tau.data(), rw, got.data());
    for (int q = 0; q < n; ++q) {
      if (!same_bits(got[static_cast<std::size_t>(q)], want[static_cast<std::size_t>(q)])) {
        ADD_FAILURE() << name() << " pixel " << q << " of " << n << ": " << got[static_cast<std::size_t>(q)] << " vs "
                      << want[static_cast<std::size_t>(q)];
        ++mismatches;
      }
    }
  }
  return mismatches;
}

TEST_P(TimeSurfaceKernels, BilerpOfDistortedRowsIsBitIdentical) {
  const int rw = 346, rh = 260;
  Rng rng(5);
  std::vector<float> tau = random_tau(static_cast<std::size_t>(rw) * rh + detail::kBilerpRun, rng);
  std::vector<int> planned(detail::kBilerpMaxRows + 1, 0);
  int mismatches = 0;
  for (int k = 0; k < 200; ++k) {
    const int n = 300 + static_cast<int>(rng.uniform_index(60));  // row ends at every phase
    const double slope = 0.6 + 0.8 * rng.uniform01();             // repeats (< 1) and skips (> 1)
    const double tilt = 0.1 * (rng.uniform01() - 0.5);
    const double bend = (k % 2 == 0 ? 1.0 : -1.0) * 1e-4 * static_cast<double>(rng.uniform_index(8));
    const double x0 = -20.0 + 40.0 * rng.uniform01();  // some rows start outside the raw image
    const double y0 = -5.0 + (rh + 10.0) * rng.uniform01();
    mismatches += bilerp_mismatches(distorted_row(n, rw, rh, x0, slope, y0, tilt, bend), tau, rw, &planned);
  }
  EXPECT_EQ(mismatches, 0);
  // Both paths ran: gathered blocks and planned ones spanning 1 .. kBilerpMaxRows raw rows.
  for (int rows = 0; rows <= detail::kBilerpMaxRows; ++rows)
    EXPECT_GT(planned[static_cast<std::size_t>(rows)], 0) << rows;
}

TEST_P(TimeSurfaceKernels, BilerpOfRandomAndInvalidCellsIsBitIdentical) {
  const int rw = 40, rh = 30;
  Rng rng(6);
  const std::vector<float> tau = random_tau(static_cast<std::size_t>(rw) * rh + detail::kBilerpRun, rng);
  std::vector<int> planned(detail::kBilerpMaxRows + 1, 0);
  int mismatches = 0;
  for (int k = 0; k < 100; ++k) {
    const int n = 1 + static_cast<int>(rng.uniform_index(100));
    // Consecutive cells with holes: a run (planned unless a hole falls into the block) or scattered cells.
    const bool run = k % 2 == 0;
    const auto start = static_cast<std::int32_t>(rng.uniform_index(static_cast<std::uint32_t>((rh - 1) * rw - n)));
    CellRow r;
    for (int q = 0; q < n; ++q) {
      std::int32_t c =
          run ? start + q : static_cast<std::int32_t>(rng.uniform_index(static_cast<std::uint32_t>((rh - 1) * rw)));
      if (c % rw == rw - 1) c -= 1;  // a cell's right column must exist
      if (rng.uniform_index(run ? 40 : 6) == 0) c = -1;
      r.cell.push_back(c);
      r.fx.push_back(c < 0 ? 0.0F : static_cast<float>(rng.uniform01()));
      r.fy.push_back(c < 0 ? 0.0F : static_cast<float>(rng.uniform01()));
    }
    mismatches += bilerp_mismatches(r, tau, rw, &planned);
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(planned[0], 0);
}

TEST_P(TimeSurfaceKernels, BilerpBlocksAtTheEndOfTheRawImage) {
  // Cells on the last raw rows: planned only if their runs of kBilerpRun values fit into tau; the
  // kernels never read past it (tau exactly as long as the cells need without padding, then padded).
  const int rw = 64, rh = 8;
  Rng rng(7);
  for (const std::size_t pad : {std::size_t{0}, static_cast<std::size_t>(detail::kBilerpRun)}) {
    std::vector<float> tau = random_tau(static_cast<std::size_t>(rw) * rh + pad, rng);
    CellRow r;
    for (int q = 0; q < 48; ++q) {
      r.cell.push_back((rh - 2) * rw + std::min(q + 33, rw - 2));  // the last cells, then repeats of the last
      r.fx.push_back(static_cast<float>(rng.uniform01()));
      r.fy.push_back(static_cast<float>(rng.uniform01()));
    }
    std::vector<int> planned(detail::kBilerpMaxRows + 1, 0);
    EXPECT_EQ(bilerp_mismatches(r, tau, rw, &planned), 0) << "pad " << pad;
    if (pad == 0) {
      EXPECT_EQ(planned[0], 3);  // no room for the runs of 32 after any of these bases (x0 >= 33)
    } else {
      EXPECT_EQ(planned[1], 3);
    }
  }
}

TEST_P(TimeSurfaceKernels, BilerpPlanDescribesTheCells) {
  const int rw = 346, rh = 260;
  const CellRow r = distorted_row(346, rw, rh, 10.0, 0.9, 12.0, 0.01, 3e-4);
  const int n = static_cast<int>(r.cell.size());
  std::vector<detail::BilerpBlock> blocks(static_cast<std::size_t>(n / detail::kBilerpBlock));
  detail::plan_bilerp_blocks(r.cell.data(), n, rw, static_cast<std::size_t>(rw) * rh + detail::kBilerpRun,
                             blocks.data());
  int checked = 0;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    const auto& b = blocks[i];
    if (b.rows == 0) continue;
    for (int k = 0; k < detail::kBilerpBlock; ++k) {
      const std::int32_t c = r.cell[i * detail::kBilerpBlock + static_cast<std::size_t>(k)];
      int d = 0;
      for (int j = 0; j + 1 < b.rows; ++j) d += (b.below[j] >> k) & 1;
      const std::int32_t o = c - b.base - d * rw;  // the cell's column within its run
      EXPECT_GE(o, 0);
      EXPECT_LE(o, detail::kBilerpRun - 2);
      EXPECT_EQ(c / rw, b.base / rw + d);
      ++checked;
    }
  }
  EXPECT_GT(checked, n / 2);
}

// -------------------------------------------------------------------------------------------------
// nearest_row

// Nearest raw pixels of a distorted rectified row (any raw pixel, the last column and row included).
std::vector<std::int32_t> nearest_indices(int n, int rw, int rh, double x0, double slope, double y0, double bend) {
  std::vector<std::int32_t> out;
  for (int u = 0; u < n; ++u) {
    const double t = u - n / 2.0;
    const long x = std::lround(x0 + slope * u), y = std::lround(y0 + bend * t * t);
    out.push_back(x >= 0 && y >= 0 && x < rw && y < rh ? static_cast<std::int32_t>(y * rw + x) : -1);
  }
  return out;
}

int nearest_mismatches(const std::vector<std::int32_t>& index, const std::vector<float>& tau, int rw,
                       std::vector<int>* planned) {
  const int n = static_cast<int>(index.size());
  std::vector<detail::BilerpBlock> blocks(static_cast<std::size_t>(n / detail::kBilerpBlock));
  detail::plan_bilerp_blocks(index.data(), n, rw, tau.size(), blocks.data());
  for (const auto& b : blocks) ++(*planned)[b.rows];
  int mismatches = 0;
  {
    std::vector<float> got(static_cast<std::size_t>(n), -1.0F);
    detail::nearest_row(index.data(), blocks.data(), n, tau.data(), rw, got.data());
    for (int q = 0; q < n; ++q) {
      const std::int32_t i = index[static_cast<std::size_t>(q)];
      const float want = i >= 0 ? tau[static_cast<std::size_t>(i)] : 0.0F;
      if (!same_bits(got[static_cast<std::size_t>(q)], want)) {
        ADD_FAILURE() << name() << " pixel " << q << " of " << n;
        ++mismatches;
      }
    }
  }
  return mismatches;
}

TEST_P(TimeSurfaceKernels, NearestOfDistortedRowsIsBitIdentical) {
  const int rw = 640, rh = 480;
  Rng rng(10);
  const std::vector<float> tau = random_tau(static_cast<std::size_t>(rw) * rh + detail::kBilerpRun, rng);
  std::vector<int> planned(detail::kBilerpMaxRows + 1, 0);
  int mismatches = 0;
  for (int k = 0; k < 200; ++k) {
    const int n = 600 + static_cast<int>(rng.uniform_index(60));
    const double slope = 0.6 + 0.8 * rng.uniform01();
    const double bend = (k % 2 == 0 ? 1.0 : -1.0) * 1e-4 * static_cast<double>(rng.uniform_index(8));
    const double x0 = -20.0 + 40.0 * rng.uniform01();
    const double y0 = -5.0 + (rh + 10.0) * rng.uniform01();  // rows near and beyond both image edges
    mismatches += nearest_mismatches(nearest_indices(n, rw, rh, x0, slope, y0, bend), tau, rw, &planned);
  }
  EXPECT_EQ(mismatches, 0);
  for (int rows = 0; rows <= detail::kBilerpMaxRows; ++rows)
    EXPECT_GT(planned[static_cast<std::size_t>(rows)], 0) << rows;
}

TEST_P(TimeSurfaceKernels, NearestAtTheEndOfTheRawImage) {
  // The last raw pixels (last row, last column): no read past tau with or without padding.
  const int rw = 64, rh = 8;
  Rng rng(11);
  for (const std::size_t pad : {std::size_t{0}, static_cast<std::size_t>(detail::kBilerpRun)}) {
    const std::vector<float> tau = random_tau(static_cast<std::size_t>(rw) * rh + pad, rng);
    std::vector<std::int32_t> index;
    for (int q = 0; q < 50; ++q) index.push_back((rh - 1) * rw + std::min(q + 20, rw - 1));
    index[7] = -1;  // an invalid pixel in the first block
    std::vector<int> planned(detail::kBilerpMaxRows + 1, 0);
    EXPECT_EQ(nearest_mismatches(index, tau, rw, &planned), 0) << "pad " << pad;
  }
}

// -------------------------------------------------------------------------------------------------
// raw_tau_row

std::vector<float> random_table(Rng& rng) {
  std::vector<float> t(detail::kExpTableSize);
  for (float& v : t) v = static_cast<float>(rng.uniform01());
  return t;
}

// tau_of_age written out (table index floor(min(x, limit)), linear interpolation, 0 at and beyond it).
float tau_reference(std::int64_t dt, double inv_decay, const std::vector<float>& table) {
  const double limit = static_cast<double>(detail::kExpRange) * detail::kExpSteps;
  const double x = static_cast<double>(dt) * inv_decay * detail::kExpSteps;
  if (!(x < limit)) return 0.0F;
  const auto k = static_cast<std::size_t>(x);
  const float frac = static_cast<float>(x - static_cast<double>(k));
  return table[k] + frac * (table[k + 1] - table[k]);
}

// Ages with the edge cases: 0, the exact table steps, just below / at / beyond the table's end, huge.
std::vector<std::int64_t> ages_for(std::int64_t decay_us, Rng& rng, int n) {
  const std::int64_t end_us = detail::kExpRange * decay_us;
  std::vector<std::int64_t> ages = {0,      1,          decay_us / detail::kExpSteps, decay_us, end_us - 1,
                                    end_us, end_us + 1, std::int64_t{1} << 62};
  while (static_cast<int>(ages.size()) < n) {
    ages.push_back(rng.uniform_index(4) == 0
                       ? static_cast<std::int64_t>(rng.uniform_index(1U << 31))
                       : static_cast<std::int64_t>(rng.uniform_index(static_cast<std::uint32_t>(end_us + 10))));
  }
  return ages;
}

TEST_P(TimeSurfaceKernels, RawTauAtTheTableEdgesIsBitIdentical) {
  Rng rng(8);
  const std::vector<float> table = random_table(rng);
  const std::int64_t t_us = 1'000'000'000;
  for (const std::int64_t decay_us : {std::int64_t{30'000}, std::int64_t{60'000}, std::int64_t{7}}) {
    const double inv_decay = 1.0 / static_cast<double>(decay_us);
    std::vector<std::int64_t> ages = ages_for(decay_us, rng, 1003);  // not a multiple of 8
    std::vector<std::int64_t> t_last;
    for (std::int64_t& age : ages) {
      age = std::min(age, std::int64_t{1} << 60);
      t_last.push_back(t_us - age);
      t_last.push_back(t_us - age);
    }
    for (const std::size_t n : {ages.size(), std::size_t{5}, std::size_t{0}}) {
      {
        std::vector<float> got(n + 1, -1.0F);
        detail::raw_tau_row(t_last.data(), n, t_us, inv_decay, table.data(), got.data());
        int mismatches = 0;
        for (std::size_t k = 0; k < n; ++k)
          mismatches += same_bits(got[k], tau_reference(ages[k], inv_decay, table)) ? 0 : 1;
        EXPECT_EQ(mismatches, 0) << name() << " decay " << decay_us << " n " << n;
        EXPECT_EQ(got[n], -1.0F) << "wrote past n";
      }
    }
  }
}

TEST_P(TimeSurfaceKernels, RawTauIsBitIdentical) {
  Rng rng(9);
  const std::vector<float> table = random_table(rng);
  const std::int64_t decay_us = 60'000, t_us = 5'000'000'000;
  const double inv_decay = 1.0 / static_cast<double>(decay_us);
  const std::vector<std::int64_t> ages = ages_for(decay_us, rng, 999);
  // Two polarities per pixel: the latest decides; some pixels carry times after t_us (age 0) or never fired.
  std::vector<std::int64_t> t_last;
  std::vector<std::int64_t> want_age;
  for (const std::int64_t a : ages) {
    const std::int64_t age = std::min(a, std::int64_t{1} << 60);  // times stay within +-2^61
    const std::int64_t latest = t_us - age;
    const std::int64_t other =
        rng.uniform_index(3) == 0 ? latest + 5 : latest - static_cast<std::int64_t>(rng.uniform_index(1000));
    const bool first_is_latest = rng.uniform_index(2) == 0;
    t_last.push_back(first_is_latest ? latest : other);
    t_last.push_back(first_is_latest ? other : latest);
    want_age.push_back(std::max<std::int64_t>(t_us - std::max(latest, other), 0));
  }
  t_last.push_back(-(std::int64_t{1} << 60));  // never fired (both polarities long ago)
  t_last.push_back(-(std::int64_t{1} << 60));
  want_age.push_back(t_us + (std::int64_t{1} << 60));
  const std::size_t n = want_age.size();
  {
    std::vector<float> got(n, -1.0F);
    detail::raw_tau_row(t_last.data(), n, t_us, inv_decay, table.data(), got.data());
    int mismatches = 0;
    for (std::size_t k = 0; k < n; ++k)
      mismatches += same_bits(got[k], tau_reference(want_age[k], inv_decay, table)) ? 0 : 1;
    EXPECT_EQ(mismatches, 0) << name();
  }
}

ESVO_INSTANTIATE_ISA_TESTS(TimeSurfaceKernels);

}  // namespace
}  // namespace esvo::frontend
