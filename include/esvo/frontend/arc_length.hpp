#pragma once
// The Arc* corner test on one circle of timestamps (Alzugaray & Chli 2018): the circles, the length of
// the newest arc (the walk of the reference, rule 4) and the arc rule. ArcStarDetector (arc_star.hpp)
// runs it on its event maps.

#include <array>
#include <cstdint>
#include <utility>

namespace esvo::frontend {

// clang-format off
// Circle offsets (dx, dy) in the fixed order of the reference.
inline constexpr int kSmallCircleSize = 16;
inline constexpr int kLargeCircleSize = 20;
inline constexpr std::array<std::array<int, 2>, kSmallCircleSize> kSmallCircle{{
    {0, 3}, {1, 3}, {2, 2}, {3, 1}, {3, 0}, {3, -1}, {2, -2}, {1, -3},
    {0, -3}, {-1, -3}, {-2, -2}, {-3, -1}, {-3, 0}, {-3, 1}, {-2, 2}, {-1, 3}}};
inline constexpr std::array<std::array<int, 2>, kLargeCircleSize> kLargeCircle{{
    {0, 4}, {1, 4}, {2, 3}, {3, 2}, {4, 1}, {4, 0}, {4, -1}, {3, -2}, {2, -3}, {1, -4},
    {0, -4}, {-1, -4}, {-2, -3}, {-3, -2}, {-4, -1}, {-4, 0}, {-4, 1}, {-3, 2}, {-2, 3}, {-1, 4}}};
// clang-format on

// The length of the newest arc on one circle of N values (README "Arc* corner detector", rule 4).
// `w` holds the circle values in circle order TWICE (w[i] == w[i + N], 2N values), so that both
// frontiers move without a modulo: right runs k+1, k+2, ... and left k+N-1, k+N-2, ... .
// `on_step(it, index)` is called for every frontier step it = 1 .. N-1 with the circle index taken
// (tests observe the traversal order with it; the default does nothing and compiles away).
struct NoArcTrace {
  void operator()(int /*it*/, int /*index*/) const noexcept {}
};
template <int N, int MinArc, class OnStep = NoArcTrace>
[[nodiscard]] inline int arc_length_doubled(const std::int64_t* w, OnStep&& on_step = {}) noexcept {
  static_assert(N > 2 && MinArc >= 1 && MinArc < N);
  int k = 0;
  std::int64_t seg_min = w[0];
  for (int i = 1; i < N; ++i) {  // the first maximum in circle order
    if (w[i] > seg_min) {
      seg_min = w[i];
      k = i;
    }
  }
  int right = k + 1;
  int left = k + N - 1;
  std::int64_t right_val = w[right];
  std::int64_t left_val = w[left];
  std::int64_t right_min = right_val;
  std::int64_t left_min = left_val;
  // Plain branches: measured faster than a select-only (cmov) loop, because with branches the loads
  // leave the dependency chain (the branch predictor runs ahead).
  for (int it = 1; it < MinArc; ++it) {  // it < m: unconditional
    if (right_val > left_val) {          // ties go left
      on_step(it, right % N);
      if (right_min < seg_min) seg_min = right_min;
      right_val = w[++right];
      if (right_val < right_min) right_min = right_val;
    } else {
      on_step(it, left % N);
      if (left_min < seg_min) seg_min = left_min;
      left_val = w[--left];
      if (left_val < left_min) left_min = left_val;
    }
  }
  int size = MinArc;
  for (int it = MinArc; it < N; ++it) {  // it >= m: only if the side is not older than the segment
    if (right_val > left_val) {
      on_step(it, right % N);
      if (right_val >= seg_min) {
        size = it + 1;
        if (right_min < seg_min) seg_min = right_min;
      }
      right_val = w[++right];
      if (right_val < right_min) right_min = right_val;
    } else {
      on_step(it, left % N);
      if (left_val >= seg_min) {
        size = it + 1;
        if (left_min < seg_min) seg_min = left_min;
      }
      left_val = w[--left];
      if (left_val < left_min) left_min = left_val;
    }
  }
  return size;
}

// Same on N values given once (copies them into a doubled buffer).
template <int N, int MinArc, class OnStep = NoArcTrace>
[[nodiscard]] inline int arc_length(const std::int64_t* v, OnStep&& on_step = {}) noexcept {
  std::array<std::int64_t, 2 * N> w;
  for (int i = 0; i < N; ++i) {
    w[static_cast<std::size_t>(i)] = v[i];
    w[static_cast<std::size_t>(i + N)] = v[i];
  }
  return arc_length_doubled<N, MinArc>(w.data(), std::forward<OnStep>(on_step));
}

[[nodiscard]] constexpr bool arc_length_passes(int size, int n, int min_arc, int max_arc) noexcept {
  return size <= max_arc || (size >= n - max_arc && size <= n - min_arc);
}

// The arc rule: the circle passes if the newest arc length is <= M or in [N - M, N - m].
template <int N, int MinArc, int MaxArc>
[[nodiscard]] inline bool arc_passes(const std::int64_t* v) noexcept {
  static_assert(MinArc <= MaxArc && MaxArc < N);
  return arc_length_passes(arc_length<N, MinArc>(v), N, MinArc, MaxArc);
}

}  // namespace esvo::frontend
