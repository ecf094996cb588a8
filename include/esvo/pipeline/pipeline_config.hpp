#pragma once
// Configuration of the odometry pipeline: estimate trigger and failure policy.

#include <cstdint>

#include "esvo/config/visit.hpp"

namespace esvo::pipeline {

enum class FailurePolicy { Hold, ConstantVelocity };
inline constexpr config::EnumNames<FailurePolicy, 2> kFailurePolicyNames{{
    {"hold", FailurePolicy::Hold}, {"constant_velocity", FailurePolicy::ConstantVelocity}}};

struct TriggerConfig {
  int events_per_estimate = 10'000;        // N left events per estimate (paper: 10 000 MVSEC, 150 000 DSEC)
  std::int64_t max_interval_us = 100'000;  // also estimate when this much time passed ...
  int min_events = 1'000;                  // ... with at least this many new left events
  bool operator==(const TriggerConfig&) const = default;
};

struct PipelineConfig {
  TriggerConfig trigger;
  FailurePolicy failure_policy = FailurePolicy::Hold;
  bool operator==(const PipelineConfig&) const = default;
};

template <class V>
void visit_fields(V& v, TriggerConfig& c) {
  v.field("events_per_estimate", c.events_per_estimate, "left events per estimate (N)", config::at_least(1));
  v.field("max_interval_us", c.max_interval_us, "maximum time between estimates [µs]",
          config::greater_than<std::int64_t>(0));
  v.field("min_events", c.min_events, "minimum new left events for a max-interval estimate", config::at_least(0));
}
template <class V>
void visit_fields(V& v, PipelineConfig& c) {
  v.object("trigger", c.trigger, "adaptive estimate trigger");
  v.enumeration("failure_policy", c.failure_policy, kFailurePolicyNames,
                "pose after a failed estimate: hold, or constant_velocity");
}

}  // namespace esvo::pipeline
