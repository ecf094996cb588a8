#pragma once
// Drift while the camera stands still: over each interval [t0, t1] in which the reference is known
// to be at rest (the simulator's hover intervals, sim.json), the distance between the first and the
// last estimated position inside it. Frame-free: a norm of a position difference in one world frame.

#include <cstdint>
#include <vector>

#include "esvo/common/types.hpp"
#include "esvo/geometry/se3.hpp"

namespace esvo::eval {

struct StillDrift {
  TimeWindow interval;      // [t0, t1] (both inclusive here), absolute µs
  std::uint32_t poses = 0;  // estimated poses inside it
  double drift_m = 0.0;     // |p(last) - p(first)|; 0 with fewer than two poses
};

// `t_us` ascending, one pose per time.
[[nodiscard]] std::vector<StillDrift> still_drift(const std::vector<std::int64_t>& t_us, const std::vector<SE3>& poses,
                                                  const std::vector<TimeWindow>& intervals);

}  // namespace esvo::eval
