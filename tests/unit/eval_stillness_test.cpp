// Drift over the intervals where the reference stands still.
#include <gtest/gtest.h>

#include "esvo/common/error.hpp"
#include "esvo/eval/stillness.hpp"

namespace esvo::eval {
namespace {

SE3 at(double x, double y, double z) { return SE3(SO3(), Vec3(x, y, z)); }

TEST(StillDrift, FirstToLastPoseInsideEachInterval) {
  const std::vector<std::int64_t> t{100, 200, 300, 400, 500};
  const std::vector<SE3> p{at(0, 0, 0), at(1, 0, 0), at(1, 0.03, 0.04), at(5, 5, 5), at(9, 9, 9)};
  const auto d = still_drift(t, p, {{200, 300}, {150, 450}, {410, 420}, {500, 900}});
  ASSERT_EQ(d.size(), 4U);
  EXPECT_EQ(d[0].poses, 2U);  // both ends inclusive
  EXPECT_NEAR(d[0].drift_m, 0.05, 1e-12);
  EXPECT_EQ(d[1].poses, 3U);  // 200, 300, 400: first to last, not the largest excursion
  EXPECT_NEAR(d[1].drift_m, (Vec3(5, 5, 5) - Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_EQ(d[2].poses, 0U);
  EXPECT_EQ(d[2].drift_m, 0.0);
  EXPECT_EQ(d[3].poses, 1U);  // one pose: no drift measurable
  EXPECT_EQ(d[3].drift_m, 0.0);
  EXPECT_EQ(d[3].interval, (TimeWindow{500, 900}));
}

TEST(StillDrift, MismatchedInputsAreRejected) { EXPECT_THROW((void)still_drift({1, 2}, {SE3()}, {}), esvo::Error); }

}  // namespace
}  // namespace esvo::eval
