// The matching and memo kernels of src/frontend/kernels/ at each instruction-set level (test::IsaTest)
// against their plain C++ twins, bit for bit: window_dots, row_candidates, refine_lk_strided, box3_rows and
// window_stats, on random data with every row length up to a few vectors and odd strides.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include "esvo/common/rng.hpp"
#include "frontend/lk.hpp"
#include "frontend/surface_rows.hpp"
#include "frontend/zncc.hpp"
#include "support/lanes_isa.hpp"

namespace esvo::frontend {
namespace {

class FrontendKernels : public test::IsaTest {};

template <class T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

std::vector<float> random_values(std::size_t n, Rng& rng) {
  std::vector<float> v(n);
  for (float& x : v) x = rng.uniform_index(6) == 0 ? 0.0F : static_cast<float>(rng.uniform01());
  return v;
}

TEST_P(FrontendKernels, WindowDotsEqualsItsTwin) {
  Rng rng(31);
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 90;
    const std::ptrdiff_t stride = n + kPatchSide + static_cast<std::ptrdiff_t>(rng.uniform_index(7));
    const std::vector<float> values = random_values(static_cast<std::size_t>(stride * kPatchSide), rng);
    std::vector<float> d(kPatchSize);
    for (float& x : d) x = static_cast<float>(rng.uniform(-0.5, 0.5));
    std::vector<float> got(static_cast<std::size_t>(n) + 1, -7.0F), want(got);
    window_dots(d.data(), values.data(), stride, n, got.data());
    window_dots_scalar(d.data(), values.data(), stride, n, want.data());
    ASSERT_TRUE(same_bits(got, want)) << "n " << n;
  }
}

TEST_P(FrontendKernels, RowCandidatesEqualsItsTwin) {
  Rng rng(32);
  int candidates = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int n = 1 + trial % 70;
    std::vector<float> dots(static_cast<std::size_t>(n));
    std::vector<double> mean(dots.size()), ss(dots.size());
    for (std::size_t k = 0; k < dots.size(); ++k) {
      dots[k] = static_cast<float>(rng.uniform(-2.0, 2.0));
      mean[k] = rng.uniform(0.0, 1.0);
      ss[k] = rng.uniform_index(8) == 0 ? 0.0 : rng.uniform(0.0, 3.0);
    }
    const double bb = rng.uniform(0.0, 1.0), dsum = rng.uniform(-0.2, 0.2);
    std::vector<std::uint8_t> got((static_cast<std::size_t>(n) + 3) / 4, 0), want(got);
    const bool any_got = row_candidates(dots.data(), mean.data(), ss.data(), bb, dsum, n, got.data());
    const bool any_want = row_candidates_scalar(dots.data(), mean.data(), ss.data(), bb, dsum, n, want.data());
    ASSERT_EQ(any_got, any_want) << "n " << n;
    ASSERT_TRUE(same_bits(got, want)) << "n " << n;
    candidates += any_want ? 1 : 0;
  }
  EXPECT_GT(candidates, 100);
}

// LK from every start in a block of random values and of smooth bumps shifted by a fraction (converging,
// leaving the +-1 px box, degenerate), 1D and 2D, with the iteration limits of the configurations.
TEST_P(FrontendKernels, RefineLkEqualsItsTwin) {
  Rng rng(33);
  const int cols = 15, rows = 13;
  int refined = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<float> block(static_cast<std::size_t>(cols * rows));
    const double sx = rng.uniform(-1.2, 1.2), sy = rng.uniform(-1.2, 1.2);
    for (int r = 0; r < rows; ++r) {
      for (int q = 0; q < cols; ++q) {
        const double dx = q - 7.0 - sx, dy = r - 6.0 - sy;
        block[static_cast<std::size_t>(r * cols + q)] =
            trial % 3 == 0 ? static_cast<float>(rng.uniform01())
                           : static_cast<float>(std::exp(-(dx * dx + dy * dy) / (2.0 + trial % 5)));
      }
    }
    Descriptor d{};
    for (int k = 0; k < kPatchSize; ++k) {
      const int r = k / kPatchSide, q = k % kPatchSide;
      d[static_cast<std::size_t>(k)] = block[static_cast<std::size_t>((r + 4) * cols + q + 5)];
    }
    if (!normalize_patch(d.data(), kPatchSize, d.data())) continue;
    for (const bool two_d : {true, false}) {
      for (const int iterations : {1, 2, kLkMaxIterations}) {
        const int q0 = 3 + trial % 4, r0 = 2 + trial % 5;
        Vec2 got(-9.0, -9.0), want(-9.0, -9.0);
        const bool ok = refine_lk_strided(d, block.data(), cols, cols, rows, q0, r0, two_d, &got, iterations);
        const bool ok_twin =
            refine_lk_strided_scalar(d, block.data(), cols, cols, rows, q0, r0, two_d, &want, iterations);
        ASSERT_EQ(ok, ok_twin) << "trial " << trial;
        ASSERT_EQ(std::memcmp(got.data(), want.data(), sizeof(double) * 2), 0) << "trial " << trial;
        refined += ok ? 1 : 0;
      }
    }
  }
  EXPECT_GT(refined, 150);
}

TEST_P(FrontendKernels, SurfaceRowsEqualTheirTwins) {
  Rng rng(34);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 12 + trial * 3, h = 9 + trial % 7;
    const std::vector<float> tau = random_values(static_cast<std::size_t>(w * h), rng);
    const int u_beg = 1 + trial % 3, u_end = w - 1 - trial % 2;
    std::vector<float> got(tau.size(), -1.0F), want(got);
    detail::box3_rows(tau.data(), w, u_beg, u_end, 1, h - 1, got.data());
    detail::box3_rows_scalar(tau.data(), w, u_beg, u_end, 1, h - 1, want.data());
    ASSERT_TRUE(same_bits(got, want)) << "box3, w " << w;
    const int s_beg = kPatchRadius + trial % 2, s_end = w - kPatchRadius - trial % 3;
    const int v_beg = kPatchRadius, v_end = h - kPatchRadius;
    const std::size_t hsize =
        static_cast<std::size_t>(detail::kRowSumStride) * static_cast<std::size_t>(v_end - v_beg + 4);
    std::vector<double> hs_got(hsize, -1.0), hq_got(hsize, -1.0), hs_want(hs_got), hq_want(hq_got);
    std::vector<double> m_got(tau.size(), -1.0), s_got(tau.size(), -1.0), m_want(m_got), s_want(s_got);
    detail::window_stats(tau.data(), w, s_beg, s_end, v_beg, v_end, hs_got.data(), hq_got.data(), m_got.data(),
                         s_got.data());
    detail::window_stats_scalar(tau.data(), w, s_beg, s_end, v_beg, v_end, hs_want.data(), hq_want.data(),
                                m_want.data(), s_want.data());
    ASSERT_TRUE(same_bits(m_got, m_want) && same_bits(s_got, s_want)) << "window stats, w " << w;
  }
}

ESVO_INSTANTIATE_ISA_TESTS(FrontendKernels);

}  // namespace
}  // namespace esvo::frontend
