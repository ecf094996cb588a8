// TriggerConfig::noise_only: which failed intervals count as sensor noise (quiet, never interpolated).
#include <gtest/gtest.h>

#include "esvo/pipeline/pipeline_config.hpp"

namespace esvo::pipeline {
namespace {

TriggerConfig mvsec_like() {
  TriggerConfig c;
  c.max_interval_us = 100'000;
  c.min_events = 3'000;
  c.max_flow_px = 4.0;
  return c;
}

TEST(TriggerNoiseOnly, MaxIntervalComparesSceneEventsWithMinEvents) {
  const TriggerConfig c = mvsec_like();
  EXPECT_TRUE(c.noise_only(2'999.0, 100'000));
  EXPECT_FALSE(c.noise_only(3'000.0, 100'000));
  EXPECT_TRUE(c.noise_only(-500.0, 100'000));  // more noise estimated than events
}

TEST(TriggerNoiseOnly, ShortIntervalsAreJudgedPerMaxInterval) {
  const TriggerConfig c = mvsec_like();
  // A hover cut into 38 ms flow-capped intervals: ~100 scene events each is ~260 per 100 ms.
  EXPECT_TRUE(c.noise_only(100.0, 38'000));
  // A sparse scene moving fast: 2 300 scene events in 40 ms are 5 750 per 100 ms.
  EXPECT_FALSE(c.noise_only(2'300.0, 40'000));
  // The same count is noise over the full interval, not over a fifth of it.
  EXPECT_TRUE(c.noise_only(1'000.0, 100'000));
  EXPECT_FALSE(c.noise_only(1'000.0, 20'000));
}

TEST(TriggerNoiseOnly, OffWithoutDiscountOrInterval) {
  TriggerConfig c = mvsec_like();
  c.discount_noise = false;
  EXPECT_FALSE(c.noise_only(0.0, 100'000));
  c.discount_noise = true;
  EXPECT_FALSE(c.noise_only(0.0, 0));
}

}  // namespace
}  // namespace esvo::pipeline
