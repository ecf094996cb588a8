// The cross-field rules of the frontend configuration (check() beside each options struct).
#include <gtest/gtest.h>

#include "esvo/frontend/frontend_config.hpp"

namespace esvo::frontend {
namespace {

TEST(FrontendConfigCheck, DefaultsPass) { EXPECT_TRUE(FrontendConfig{}.check().empty()); }

TEST(FrontendConfigCheck, NearRadiusMustStayBelowTheSearchRadius) {
  FrontendConfig c;
  c.temporal.search_radius_px = 6.0;
  for (const double near : {0.0, 2.0, 5.9}) {
    c.temporal.near_radius_px = near;
    EXPECT_TRUE(c.check().empty()) << near;
  }
  for (const double near : {6.0, 9.0}) {
    c.temporal.near_radius_px = near;
    const std::vector<ConfigIssue> v = c.check();
    ASSERT_EQ(v.size(), 1U) << near;
    EXPECT_EQ(v[0].pointer, "/temporal/near_radius_px");
    EXPECT_NE(v[0].message.find("near_radius_px < search_radius_px (6)"), std::string::npos) << v[0].message;
  }
}

TEST(FrontendConfigCheck, DepthRangeMustNotBeEmpty) {
  FrontendConfig c;
  c.stereo.min_depth_m = 5.0;
  c.stereo.max_depth_m = 5.0;
  const std::vector<ConfigIssue> v = c.check();
  ASSERT_EQ(v.size(), 1U);
  EXPECT_EQ(v[0].pointer, "/stereo/max_depth_m");
  c.stereo.max_depth_m = 5.5;
  EXPECT_TRUE(c.check().empty());
}

}  // namespace
}  // namespace esvo::frontend
