#pragma once
// Timestamp association exactly as rpg_trajectory_evaluation (associate_timestamps.associate, the
// TUM associate.py scheme): every pair (estimate a, reference b) with |t_a - t_b| < max_diff is a
// candidate; candidates are taken greedily by (|Δt|, a, b) ascending (Python tuple order), each
// index at most once; the result is sorted by estimate index.
//
// Time differences are computed like rpg does, in double seconds: each int64 ns timestamp is
// converted to the double nearest to its exact decimal value (what Python's float() of the file's
// text gives for timestamps with at most 9 decimals), and |a - b| is evaluated in double. This makes
// ties and threshold cases resolve exactly as in rpg. Runs in O(N log N + C log C) where C is the
// number of candidate pairs (≈ N · 2·max_diff · reference rate), instead of rpg's O(N²).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace esvo::eval {

struct IndexPair {
  std::size_t estimate = 0;
  std::size_t reference = 0;
  bool operator==(const IndexPair&) const = default;
};

// The double Python's float() would give for the decimal text of `t_ns` nanoseconds.
[[nodiscard]] double ns_to_seconds_as_parsed(std::int64_t t_ns);

[[nodiscard]] std::vector<IndexPair> associate(std::span<const std::int64_t> estimate_t_ns,
                                               std::span<const std::int64_t> reference_t_ns, double max_diff_s);

}  // namespace esvo::eval
