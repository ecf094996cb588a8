#include "esvo/eval/statistics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace esvo::eval {

Stats compute_statistics(std::span<const double> values) {
  Stats s;
  const std::size_t n = values.size();
  if (n == 0) return s;  // rpg writes zeros with num_samples 0
  s.num_samples = n;
  const double nd = static_cast<double>(n);

  bool any_nan = false;
  double sum = 0.0;
  double sum_sq = 0.0;
  for (const double v : values) {
    any_nan = any_nan || std::isnan(v);
    sum += v;
    sum_sq += v * v;
  }
  s.rmse = std::sqrt(sum_sq / nd);
  s.mean = sum / nd;
  double var = 0.0;
  for (const double v : values) {
    const double d = std::abs(v - s.mean);
    var += d * d;
  }
  s.std = std::sqrt(var / nd);

  if (any_nan) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    s.rmse = s.mean = s.median = s.std = s.min = s.max = nan;
    return s;
  }
  const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
  s.min = *mn;
  s.max = *mx;

  std::vector<double> sorted(values.begin(), values.end());
  const std::size_t half = n / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(half), sorted.end());
  const double upper = sorted[half];
  if (n % 2 == 1) {
    s.median = upper;
  } else {
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(half));
    s.median = (lower + upper) / 2.0;
  }
  return s;
}

}  // namespace esvo::eval
