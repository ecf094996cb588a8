// App: the schemas of run's outputs (metrics.json sections in order, estimates.jsonl lines) and the
// sim.json hover intervals, without running a sequence.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <limits>
#include <string>
#include <vector>

#include "app/outputs.hpp"
#include "app/sim_json.hpp"
#include "esvo/common/error.hpp"
#include "esvo/io/atomic_file.hpp"
#include "support/temp_dir.hpp"

namespace esvo::app {
namespace {

TEST(Metrics, SectionsInSchemaOrder) {
  RunMetrics r;
  r.kind = io::DatasetKind::Mvsec;
  r.window = {1'000'000, 3'000'000};
  r.events_left = 600;
  r.events_right = 400;
  r.tally.estimates = 3;
  r.tally.ok = 2;
  r.tally.held = 1;
  r.evaluation = {{"skipped", "no reference given or found"}};
  r.wall_s = 0.5;
  r.stage_ns = {1000, 2000, 3000};
  const OrderedJson m = metrics_json(r);
  std::vector<std::string> keys;
  for (const auto& [key, value] : m.items()) keys.push_back(key);
  EXPECT_THAT(keys, ::testing::ElementsAre("schema_version", "tool", "config_hash", "seed", "input", "counts",
                                           "evaluation", "throughput", "timing", "provenance"));
  EXPECT_EQ(m["input"]["kind"], "mvsec");
  EXPECT_EQ(m["counts"]["ok"], 2);
  EXPECT_EQ(m["evaluation"]["skipped"], "no reference given or found");
  EXPECT_DOUBLE_EQ(m["throughput"]["events_per_s"].get<double>(), 2000.0);
  EXPECT_DOUBLE_EQ(m["throughput"]["realtime_factor"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(m["timing"]["per_stage_ns_per_event"]["pose"].get<double>(), 3.0);
}

TEST(Metrics, NoWallTimeGivesZeroRates) {
  EXPECT_EQ(realtime_factor({0, 1'000'000}, 0.0), 0.0);
  EXPECT_EQ(events_per_second(100, 0.0), 0.0);
}

TEST(Estimates, OneLinePerRecordWithNullForANonFiniteRmse) {
  pipeline::EstimateRecord rec;
  rec.t_us = 42;
  rec.status = "failed:too_few_inliers";
  rec.samples = {{1, 2, 3}};
  rec.rmse_px = std::numeric_limits<double>::quiet_NaN();
  const OrderedJson j = estimate_json(rec);
  EXPECT_EQ(j["t_us"], 42);
  EXPECT_EQ(j["samples"], OrderedJson::parse("[[1, 2, 3]]"));
  EXPECT_TRUE(j["rmse_px"].is_null());
  EXPECT_EQ(j.dump().find('\n'), std::string::npos);
}

TEST(SimJson, HoverIntervals) {
  test::TempDir dir;
  EXPECT_TRUE(simulated_hover_intervals(dir.path()).empty());  // no sim.json
  io::write_file_atomic(dir / "sim.json", R"({"hover_intervals_us": [[10, 20], [30, 40]]})");
  EXPECT_EQ(simulated_hover_intervals(dir.path()), (std::vector<TimeWindow>{{10, 20}, {30, 40}}));
  io::write_file_atomic(dir / "sim.json", R"({"hover_intervals_us": [[10]]})");
  EXPECT_THROW((void)simulated_hover_intervals(dir.path()), DataError);
  io::write_file_atomic(dir / "sim.json", R"({"preset": "mvsec_indoor_flying"})");
  EXPECT_TRUE(simulated_hover_intervals(dir.path()).empty());
}

}  // namespace
}  // namespace esvo::app
