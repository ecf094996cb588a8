// The matching and memo kernels of src/frontend/kernels/ at each instruction-set level (test::IsaTest)
// against their plain C++ twins, bit for bit: window_dots, row_candidates, lk_sums, box3_rows and
// window_stats, on random data with every row length up to a few vectors and odd strides.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <vector>

#include "esvo/common/rng.hpp"
#include "frontend/lk_sums.hpp"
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

TEST_P(FrontendKernels, LkSumsEqualsItsTwin) {
  Rng rng(33);
  const std::ptrdiff_t stride = 11;
  for (int trial = 0; trial < 500; ++trial) {
    const std::vector<float> block = random_values(static_cast<std::size_t>(stride * 8), rng);
    double d[kLkLanes] = {}, mask[kLkLanes] = {};
    for (int k = 0; k < kPatchSize; ++k) {
      d[k] = rng.uniform(-0.4, 0.4);
      mask[k] = 1.0;
    }
    const double fx = trial % 5 == 0 ? 0.0 : rng.uniform01(), fy = trial % 3 == 0 ? 0.0 : rng.uniform01();
    const bool lower = trial % 2 == 0;
    LkSums got, want;
    lk_sums(block.data() + 1, stride, fx, fy, lower, d, mask, &got);
    lk_sums_scalar(block.data() + 1, stride, fx, fy, lower, d, mask, &want);
    ASSERT_EQ(std::memcmp(&got, &want, sizeof got), 0) << "trial " << trial;
  }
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
    const int hstride = s_end - s_beg + trial % 4;
    const std::size_t hsize = static_cast<std::size_t>(hstride) * static_cast<std::size_t>(v_end - v_beg + 4);
    std::vector<double> hs_got(hsize, -1.0), hq_got(hsize, -1.0), hs_want(hs_got), hq_want(hq_got);
    std::vector<double> m_got(tau.size(), -1.0), s_got(tau.size(), -1.0), m_want(m_got), s_want(s_got);
    detail::window_stats(tau.data(), w, s_beg, s_end, v_beg, v_end, hstride, hs_got.data(), hq_got.data(), m_got.data(),
                         s_got.data());
    detail::window_stats_scalar(tau.data(), w, s_beg, s_end, v_beg, v_end, hstride, hs_want.data(), hq_want.data(),
                                m_want.data(), s_want.data());
    ASSERT_TRUE(same_bits(m_got, m_want) && same_bits(s_got, s_want)) << "window stats, w " << w;
  }
}

ESVO_INSTANTIATE_ISA_TESTS(FrontendKernels);

}  // namespace
}  // namespace esvo::frontend
