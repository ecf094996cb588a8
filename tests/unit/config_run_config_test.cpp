// Config: golden defaults, round trip, every struct member visited, table of invalid configs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "esvo/common/error.hpp"
#include "esvo/config/run_config_json.hpp"
#include "esvo/io/atomic_file.hpp"
#include "support/temp_dir.hpp"

namespace esvo::config {
namespace {

using ::testing::HasSubstr;

TEST(RunConfig, DefaultsEqualGoldenFile) {
  const std::string golden = test::slurp(std::filesystem::path(ESVO_SOURCE_DIR) / "configs/defaults.json");
  ASSERT_FALSE(golden.empty()) << "configs/defaults.json is missing";
  EXPECT_EQ(to_json_string(RunConfig{}), golden)
      << "a config field changed: regenerate with `esvo-cli validate --defaults > configs/defaults.json`";
}

TEST(RunConfig, EveryStructMemberIsVisited) {
  RunConfig c;
  FieldCountVisitor v;
  v.object("", c, "");
  EXPECT_THAT(v.mismatches(), ::testing::IsEmpty());
}

TEST(RunConfig, RoundTripDefaults) {
  const RunConfig c;
  EXPECT_EQ(parse_run_config(Json::parse(to_json(c).dump()), "test"), c);
}

TEST(RunConfig, RoundTripNonDefault) {
  RunConfig c;
  c.random_seed = 42;
  c.input.dataset = io::DatasetKind::Dsec;
  c.input.path = "/data/seq";
  c.input.window.origin = io::WindowOrigin::FirstPose;
  c.input.window.begin_s = 10.5;
  c.input.window.duration_s = 25.0;
  c.input.read_chunk_us = 7000;
  c.input.unsorted_policy = io::UnsortedPolicy::Drop;
  c.frontend.arc_star.filter_us = 10000;
  c.frontend.time_surface.smoothing = frontend::DescriptorSmoothing::None;
  c.frontend.stereo.mode = frontend::StereoMode::Corners;
  c.frontend.stereo.max_depth_m = 60.0;
  c.estimation.ransac.iterations = 50;
  c.estimation.ransac.inlier_threshold_px = 3.0;
  c.pipeline.trigger.events_per_estimate = 150000;
  c.pipeline.failure_policy = pipeline::FailurePolicy::ConstantVelocity;
  c.evaluation.alignment = eval::Alignment::Sim3;
  c.output.write_estimates = false;
  const RunConfig back = parse_run_config(Json::parse(to_json(c).dump()), "test");
  EXPECT_EQ(back, c);
  EXPECT_NE(back, RunConfig{});
}

TEST(RunConfig, MinimalConfigNeedsOnlySchemaVersion) {
  EXPECT_EQ(parse_run_config(Json::parse(R"({"schema_version": 1})"), "t"), RunConfig{});
}

struct InvalidCase {
  const char* json;
  const char* pointer;
  const char* message;
};

// Test names show the field, not the struct's bytes.
void PrintTo(const InvalidCase& c, std::ostream* os) { *os << c.pointer; }

class InvalidConfig : public ::testing::TestWithParam<InvalidCase> {};

TEST_P(InvalidConfig, NamesPointerAndProblem) {
  const auto& p = GetParam();
  try {
    (void)parse_run_config(Json::parse(p.json), "bad.json");
    FAIL() << "expected a ConfigError for " << p.json;
  } catch (const ConfigError& e) {
    ASSERT_EQ(e.issues().size(), 1U) << e.what();
    EXPECT_EQ(e.issues()[0].pointer, p.pointer);
    EXPECT_THAT(e.issues()[0].message, HasSubstr(p.message));
    EXPECT_THAT(std::string(e.what()), HasSubstr("bad.json"));
  }
}

INSTANTIATE_TEST_SUITE_P(
    Table, InvalidConfig,
    ::testing::Values(
        InvalidCase{R"({})", "/schema_version", "required"},
        InvalidCase{R"({"schema_version": 2})", "/schema_version", "violated constraint"},
        InvalidCase{R"({"schema_version": 1, "frontend": {"arc_star": {"filter_ms": 5}}})",
                    "/frontend/arc_star/filter_ms", "did you mean \"filter_us\""},
        InvalidCase{R"({"schema_version": 1, "estimation": {"ransac": {"iterations": -5}}})",
                    "/estimation/ransac/iterations", "= -5: violated constraint: iterations in [1, 100000]"},
        InvalidCase{R"({"schema_version": 1, "estimation": {"ransac": {"iterations": 2.5}}})",
                    "/estimation/ransac/iterations", "expected an integer"},
        InvalidCase{R"({"schema_version": 1, "frontend": {"stereo": {"min_zncc": 1.3}}})", "/frontend/stereo/min_zncc",
                    "in [-1, 1]"},
        InvalidCase{R"({"schema_version": 1, "frontend": {"stereo": {"min_zncc": "high"}}})",
                    "/frontend/stereo/min_zncc", "expected a number"},
        InvalidCase{R"({"schema_version": 1, "input": {"dataset": "mvsec2"}})", "/input/dataset",
                    "must be one of \"auto\", \"mvsec\", \"dsec\", \"text\""},
        InvalidCase{R"({"schema_version": 1, "input": 3})", "/input", "expected an object"},
        InvalidCase{R"({"schema_version": 1, "random_seed": -1})", "/random_seed", "non-negative integer"},
        InvalidCase{R"({"schema_version": 1, "output": {"write_estimates": 1}})", "/output/write_estimates",
                    "expected a boolean"},
        InvalidCase{R"({"schema_version": 1, "frontend": {"stereo": {"min_depth_m": 5, "max_depth_m": 2}}})",
                    "/frontend/stereo/max_depth_m", "max_depth_m > min_depth_m"},
        // Cross-field rules of the module configs' check().
        InvalidCase{R"({"schema_version": 1, "input": {"sensor_width_px": 640}})", "/input/sensor_height_px",
                    "given together"},
        InvalidCase{R"({"schema_version": 1, "pipeline": {"trigger": {"events_per_estimate": 500}}})",
                    "/pipeline/trigger/min_events",
                    "= 1000: violated constraint: min_events <= events_per_estimate (500)"},
        InvalidCase{R"({"schema_version": 1, "pipeline": {"keyframe": {"min_flow_px": 0.5, "still_flow_px": 0.6}}})",
                    "/pipeline/keyframe/still_flow_px", "still_flow_px < min_flow_px (0.5)"},
        InvalidCase{R"({"schema_version": 1, "evaluation": {"alignment": "sim3", "align_frames": 1}})",
                    "/evaluation/align_frames", "alignment sim3"},
        InvalidCase{R"({"schema_version": 1, "evaluation": {"align_frames": 0}})", "/evaluation/align_frames",
                    "align_frames -1 or >= 1"}));

// Each rule is off where its fields say so: no motion threshold, or no stillness test.
TEST(RunConfig, CrossFieldRulesAllowTheirOffSettings) {
  for (const char* json : {R"({"schema_version": 1, "pipeline": {"keyframe": {"min_flow_px": 0, "still_flow_px": 1}}})",
                           R"({"schema_version": 1, "pipeline": {"keyframe": {"min_flow_px": 1, "still_flow_px": 0}}})",
                           R"({"schema_version": 1, "evaluation": {"alignment": "se3", "align_frames": 1}})"}) {
    EXPECT_NO_THROW((void)parse_run_config(Json::parse(json), "t")) << json;
  }
}

TEST(RunConfig, AllProblemsReportedAtOnce) {
  try {
    (void)parse_run_config(Json::parse(R"({"schema_version": 1, "bogus": 1,
        "estimation": {"ransac": {"iterations": "many"}}, "pipeline": {"trigger": {"min_events": -3}}})"),
                           "three.json");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.issues().size(), 3U) << e.what();
  }
}

TEST(RunConfig, OverridesGoThroughTheParser) {
  test::TempDir dir;
  const auto path = dir / "c.json";
  io::write_file_atomic(path, "// comment\n{\"schema_version\": 1}\n");
  const RunConfig c = load_run_config(path, {"/estimation/ransac/iterations=77", "/input/path=/x/y"});
  EXPECT_EQ(c.estimation.ransac.iterations, 77);
  EXPECT_EQ(c.input.path, "/x/y");
  EXPECT_THROW((void)load_run_config(path, {"/estimation/ransac/iterationz=3"}), ConfigError);
  EXPECT_THROW((void)load_run_config(path, {"no-slash=3"}), ConfigError);
}

TEST(RunConfig, NotJsonIsAConfigError) {
  test::TempDir dir;
  io::write_file_atomic(dir / "c.json", "{ \"schema_version\": 1,, }");
  EXPECT_THROW((void)load_run_config(dir / "c.json"), ConfigError);
}

// Every leaf of `config` that equals the default at the same pointer.
void collect_restated_defaults(const Json& config, const Json& defaults, const std::string& pointer,
                               std::vector<std::string>* out) {
  for (const auto& [key, value] : config.items()) {
    const std::string p = pointer + "/" + key;
    if (!defaults.contains(key)) continue;  // unknown keys are the parser's business
    if (value.is_object()) {
      collect_restated_defaults(value, defaults.at(key), p, out);
    } else if (value == defaults.at(key) && p != "/schema_version") {
      out->push_back(p);
    }
  }
}

// The shipped configs hold only what differs for their dataset: none restates a default.
TEST(RunConfig, ShippedConfigsSetOnlyNonDefaults) {
  const Json defaults = Json::parse(to_json(RunConfig{}).dump());
  for (const char* name : {"mvsec_indoor_flying.json", "dsec_zurich_city.json"}) {
    SCOPED_TRACE(name);
    const std::string text = test::slurp(std::filesystem::path(ESVO_SOURCE_DIR) / "configs" / name);
    const Json config = Json::parse(text, nullptr, /*allow_exceptions=*/true, /*ignore_comments=*/true);
    std::vector<std::string> restated;
    collect_restated_defaults(config, defaults, "", &restated);
    EXPECT_THAT(restated, ::testing::IsEmpty());
  }
}

TEST(RunConfig, ShippedConfigsAreValid) {
  for (const char* name : {"mvsec_indoor_flying.json", "dsec_zurich_city.json", "defaults.json"}) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW((void)load_run_config(std::filesystem::path(ESVO_SOURCE_DIR) / "configs" / name));
  }
}

}  // namespace
}  // namespace esvo::config
