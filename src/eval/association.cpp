#include "esvo/eval/association.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <numeric>

namespace esvo::eval {

double ns_to_seconds_as_parsed(std::int64_t t_ns) {
  // Exact decimal text "S.fffffffff" parsed with a correctly rounded parser (as Python's float()).
  char buf[48];
  const bool negative = t_ns < 0;
  const std::uint64_t mag = negative ? static_cast<std::uint64_t>(-(t_ns + 1)) + 1u : static_cast<std::uint64_t>(t_ns);
  const int len = std::snprintf(buf, sizeof buf, "%s%llu.%09llu", negative ? "-" : "",
                                static_cast<unsigned long long>(mag / 1'000'000'000ull),
                                static_cast<unsigned long long>(mag % 1'000'000'000ull));
  double value = 0.0;
  std::from_chars(buf, buf + len, value);
  return value;
}

std::vector<IndexPair> associate(std::span<const std::int64_t> estimate_t_ns,
                                 std::span<const std::int64_t> reference_t_ns, double max_diff_s) {
  std::vector<double> est_s(estimate_t_ns.size());
  std::vector<double> ref_s(reference_t_ns.size());
  for (std::size_t i = 0; i < est_s.size(); ++i) est_s[i] = ns_to_seconds_as_parsed(estimate_t_ns[i]);
  for (std::size_t i = 0; i < ref_s.size(); ++i) ref_s[i] = ns_to_seconds_as_parsed(reference_t_ns[i]);

  // Reference indices sorted by time (files are usually sorted; rpg does not require it).
  std::vector<std::size_t> order(ref_s.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return ref_s[a] < ref_s[b]; });
  std::vector<double> sorted_ref(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) sorted_ref[k] = ref_s[order[k]];

  struct Candidate {
    double diff;
    std::size_t a;
    std::size_t b;
  };
  std::vector<Candidate> candidates;
  candidates.reserve(est_s.size() * 4);
  // A margin well above the rounding of |a - b| so the window never misses a candidate; the exact
  // rpg condition is tested on each one.
  const double margin = 1e-6 + 1e-12 * max_diff_s;
  for (std::size_t a = 0; a < est_s.size(); ++a) {
    const double t = est_s[a];
    auto it = std::lower_bound(sorted_ref.begin(), sorted_ref.end(), t - max_diff_s - margin);
    for (; it != sorted_ref.end() && *it <= t + max_diff_s + margin; ++it) {
      const double diff = std::abs(t - *it);
      if (diff < max_diff_s) {
        const std::size_t b = order[static_cast<std::size_t>(it - sorted_ref.begin())];
        candidates.push_back({diff, a, b});
      }
    }
  }
  std::sort(candidates.begin(), candidates.end(), [](const Candidate& x, const Candidate& y) {
    if (x.diff != y.diff) return x.diff < y.diff;
    if (x.a != y.a) return x.a < y.a;
    return x.b < y.b;
  });
  std::vector<char> used_est(est_s.size(), 0);
  std::vector<char> used_ref(ref_s.size(), 0);
  std::vector<IndexPair> matches;
  for (const Candidate& c : candidates) {
    if (used_est[c.a] || used_ref[c.b]) continue;
    used_est[c.a] = used_ref[c.b] = 1;
    matches.push_back({c.a, c.b});
  }
  std::sort(matches.begin(), matches.end(), [](const IndexPair& x, const IndexPair& y) {
    return x.estimate != y.estimate ? x.estimate < y.estimate : x.reference < y.reference;
  });
  return matches;
}

}  // namespace esvo::eval
