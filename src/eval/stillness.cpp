#include "esvo/eval/stillness.hpp"

#include <algorithm>

#include "esvo/common/check.hpp"

namespace esvo::eval {

std::vector<StillDrift> still_drift(const std::vector<std::int64_t>& t_us, const std::vector<SE3>& poses,
                                    const std::vector<TimeWindow>& intervals) {
  ESVO_CHECK(t_us.size() == poses.size()) << t_us.size() << " times, " << poses.size() << " poses";
  std::vector<StillDrift> out;
  out.reserve(intervals.size());
  for (const TimeWindow& w : intervals) {
    StillDrift d;
    d.interval = w;
    const auto first = std::lower_bound(t_us.begin(), t_us.end(), w.begin_us);
    const auto last = std::upper_bound(t_us.begin(), t_us.end(), w.end_us);
    d.poses = static_cast<std::uint32_t>(last - first);
    if (d.poses >= 2) {
      const auto i = static_cast<std::size_t>(first - t_us.begin());
      const auto j = static_cast<std::size_t>(last - t_us.begin()) - 1;
      d.drift_m = (poses[j].translation() - poses[i].translation()).norm();
    }
    out.push_back(d);
  }
  return out;
}

}  // namespace esvo::eval
