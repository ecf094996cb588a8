#pragma once
// The whole configuration of `esvo-cli run`: one aggregate of the module config structs.
// JSON layout (configs/defaults.json is the golden file of every field at its default):
//   { "schema_version": 1, "random_seed": 0, "input": {...}, "frontend": {...}, "estimation": {...},
//     "pipeline": {...}, "evaluation": {...}, "output": {...} }

#include <cstdint>

#include "esvo/common/visit.hpp"
#include "esvo/estimation/estimation_config.hpp"
#include "esvo/eval/eval_config.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/io/input_config.hpp"
#include "esvo/pipeline/pipeline_config.hpp"

namespace esvo::config {

inline constexpr int kSchemaVersion = 1;

struct OutputConfig {
  bool write_estimates = true;  // estimates.jsonl
  bool operator==(const OutputConfig&) const = default;
};

struct RunConfig {
  int schema_version = kSchemaVersion;
  std::uint64_t random_seed = 0;
  io::InputConfig input;
  frontend::FrontendConfig frontend;
  estimation::EstimationConfig estimation;
  pipeline::PipelineConfig pipeline;
  eval::EvalConfig evaluation;
  OutputConfig output;
  bool operator==(const RunConfig&) const = default;
};

template <class V>
void visit_fields(V& v, OutputConfig& c) {
  v.field("write_estimates", c.write_estimates, "write estimates.jsonl (one line per estimate)");
}

template <class V>
void visit_fields(V& v, RunConfig& c) {
  v.field("schema_version", c.schema_version, "config schema version (required)",
          in_range(kSchemaVersion, kSchemaVersion));
  v.field("random_seed", c.random_seed, "seed of every random stream (RANSAC)");
  v.object("input", c.input, "events, calibration, reference and time window");
  v.object("frontend", c.frontend, "event maps, Arc*, descriptors, matching");
  v.object("estimation", c.estimation, "RANSAC and Gauss-Newton");
  v.object("pipeline", c.pipeline, "estimate trigger, keyframes, failure policy, world anchor");
  v.object("evaluation", c.evaluation, "evaluation against a reference");
  v.object("output", c.output, "optional output files");
}

}  // namespace esvo::config
