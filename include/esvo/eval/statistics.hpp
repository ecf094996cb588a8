#pragma once
// Summary statistics of an error vector, defined exactly as rpg_trajectory_evaluation's
// results_writer.compute_statistics (numpy semantics):
//   rmse = sqrt(Σe²/n), mean, median (numpy: mean of the two middle values for even n), std
//   (population std, numpy default ddof=0), min, max, num_samples.
// numpy's NaN propagation is reproduced: any NaN makes mean, median, std, min, max and rmse NaN;
// an inf makes rmse/mean inf and std NaN (inf - inf), as numpy does.
// An empty vector gives all zeros with num_samples = 0 (rpg's empty-length quirk).

#include <cstddef>
#include <span>

namespace esvo::eval {

struct Stats {
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  std::size_t num_samples = 0;
};

[[nodiscard]] Stats compute_statistics(std::span<const double> values);

}  // namespace esvo::eval
