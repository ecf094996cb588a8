// Simulator options: every member is visited, presets round-trip through JSON, bad values are named.
#include <gtest/gtest.h>

#include "esvo/io/json_visitors.hpp"
#include "esvo/sim/presets.hpp"

namespace esvo::sim {
namespace {

TEST(SimOptions, EveryMemberIsVisited) {
  config::FieldCountVisitor v;
  SimOptions o;
  v.object("sim", o, "");
  EXPECT_TRUE(v.mismatches().empty()) << v.mismatches().front();
}

TEST(SimOptions, PresetsRoundTripThroughJson) {
  for (const std::string& name : preset_names()) {
    const SimOptions o = preset_options(name, 3.0, 7);
    const config::Json j = config::Json::parse(config::struct_to_json(o).dump());
    EXPECT_EQ(config::parse_struct<SimOptions>(j, name), o) << name;
  }
}

TEST(SimOptions, InvalidValuesAndUnknownPresetsAreConfigErrors) {
  config::Json j = config::Json::parse(R"({"events": {"threshold_pos": -1}, "scene": {"kind": "forest"}})");
  try {
    (void)config::parse_struct<SimOptions>(j, "opts.json");
    FAIL() << "expected ConfigError";
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 2U);
    EXPECT_EQ(e.issues()[0].pointer, "/scene/kind");
    EXPECT_EQ(e.issues()[1].pointer, "/events/threshold_pos");
  }
  EXPECT_THROW((void)preset_options("no_such_preset", 1.0, 0), ConfigError);
}

}  // namespace
}  // namespace esvo::sim
