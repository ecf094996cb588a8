#pragma once
// Configuration of the evaluation that `run` performs when a reference is available.

#include <vector>

#include "esvo/common/visit.hpp"

namespace esvo::eval {

enum class Alignment { Se3, Sim3, PosYaw, None };
inline constexpr config::EnumNames<Alignment, 4> kAlignmentNames{
    {{"se3", Alignment::Se3}, {"sim3", Alignment::Sim3}, {"posyaw", Alignment::PosYaw}, {"none", Alignment::None}}};

struct EvalConfig {
  bool enabled = true;  // --no-eval turns it off
  Alignment alignment = Alignment::Se3;
  int align_frames = -1;               // -1: all matched poses
  double max_diff_s = 0.02;            // association tolerance (rpg default)
  bool interpolate_reference = false;  // for low-rate references (5-10 Hz DSEC poses)
  bool operator==(const EvalConfig&) const = default;
  // sim3 fits a scale: it needs at least 2 frames (align_frames -1 or >= 2).
  [[nodiscard]] std::vector<ConfigIssue> check() const {
    if (alignment != Alignment::Sim3 || align_frames != 1) return {};
    return {config::violated("/align_frames", align_frames, "align_frames != 1 with alignment sim3 (>= 2 frames)")};
  }
};

template <class V>
void visit_fields(V& v, EvalConfig& c) {
  v.field("enabled", c.enabled, "evaluate against the reference when one is found");
  v.enumeration("alignment", c.alignment, kAlignmentNames, "trajectory alignment before ATE");
  v.field("align_frames", c.align_frames, "poses used for alignment; -1 = all",
          config::Constraint<int>{[](const int& n) { return n == -1 || n >= 1; }, "-1 or >= 1"});
  v.field("max_diff_s", c.max_diff_s, "timestamp association tolerance [s]", config::greater_than(0.0));
  v.field("interpolate_reference", c.interpolate_reference, "interpolate the reference at the estimate times");
}

}  // namespace esvo::eval
