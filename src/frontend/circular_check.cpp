#include "esvo/frontend/circular_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "esvo/common/check.hpp"

namespace esvo::frontend {

QuadMatch quad_of(const StereoFeature& prev, const Vec2& cur_left, const Vec2& cur_right, std::uint32_t id) noexcept {
  QuadMatch q;
  q.prev_left = prev.left;
  q.prev_right = prev.right;
  q.cur_left = cur_left;
  q.cur_right = cur_right;
  q.id = id;
  return q;
}

namespace {

// Uniform grid over a point set (cell side = the search radius): the points within the radius of a
// query lie in the 3x3 cells around it. Points of a cell are kept in increasing index order.
class PointGrid {
 public:
  template <class GetPos>
  PointGrid(std::size_t n, double cell_px, GetPos&& pos) : cell_(std::max(cell_px, 1e-3)) {
    double min_x = 0, min_y = 0, max_x = 0, max_y = 0;
    bool first = true;
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 p = pos(i);
      if (!p.allFinite()) continue;
      if (first) {
        min_x = max_x = p.x();
        min_y = max_y = p.y();
        first = false;
      }
      min_x = std::min(min_x, p.x());
      min_y = std::min(min_y, p.y());
      max_x = std::max(max_x, p.x());
      max_y = std::max(max_y, p.y());
    }
    ox_ = min_x;
    oy_ = min_y;
    nx_ = static_cast<int>(std::min(4096.0, std::floor((max_x - min_x) / cell_))) + 1;
    ny_ = static_cast<int>(std::min(4096.0, std::floor((max_y - min_y) / cell_))) + 1;
    std::vector<int> cell_of(n, -1);
    start_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_) + 1, 0);
    for (std::size_t i = 0; i < n; ++i) {
      const Vec2 p = pos(i);
      if (!p.allFinite()) continue;
      const int cx = std::min(nx_ - 1, static_cast<int>(std::floor((p.x() - ox_) / cell_)));
      const int cy = std::min(ny_ - 1, static_cast<int>(std::floor((p.y() - oy_) / cell_)));
      cell_of[i] = cy * nx_ + cx;
      ++start_[static_cast<std::size_t>(cell_of[i]) + 1];
    }
    for (std::size_t c = 1; c < start_.size(); ++c) start_[c] += start_[c - 1];
    items_.resize(static_cast<std::size_t>(start_.back()));
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (cell_of[i] < 0) continue;
      items_[static_cast<std::size_t>(fill[static_cast<std::size_t>(cell_of[i])]++)] = static_cast<std::int32_t>(i);
    }
  }
  // Calls f(index) for every point in the 3x3 cells around q (a superset of those within the radius).
  template <class F>
  void near(const Vec2& q, F&& f) const {
    if (!q.allFinite() || items_.empty()) return;
    const double fx = std::floor((q.x() - ox_) / cell_);
    const double fy = std::floor((q.y() - oy_) / cell_);
    if (fx < -1.0 || fy < -1.0 || fx > nx_ || fy > ny_) return;
    const int cx = static_cast<int>(fx), cy = static_cast<int>(fy);
    for (int y = std::max(0, cy - 1); y <= std::min(ny_ - 1, cy + 1); ++y) {
      for (int x = std::max(0, cx - 1); x <= std::min(nx_ - 1, cx + 1); ++x) {
        const std::size_t c = static_cast<std::size_t>(y * nx_ + x);
        for (int k = start_[c]; k < start_[c + 1]; ++k) f(items_[static_cast<std::size_t>(k)]);
      }
    }
  }

 private:
  double cell_;
  double ox_ = 0.0, oy_ = 0.0;
  int nx_ = 1, ny_ = 1;
  std::vector<int> start_;
  std::vector<std::int32_t> items_;
};

}  // namespace

CircularResult circular_match(const std::vector<StereoFeature>& prev, const std::vector<PredictedFeature>& predicted,
                              const std::vector<FeaturePoint>& cur_left, const std::vector<StereoFeature>& cur,
                              const TemporalMatchConfig& temporal, const CircularMatchConfig& circular) {
  ESVO_CHECK(predicted.size() == prev.size()) << predicted.size() << " vs " << prev.size();
  CircularResult result;
  const double r2 = temporal.search_radius_px * temporal.search_radius_px;
  // L(t-dt) -> L(t): the best current left feature for every previous feature (ties: lower index).
  const PointGrid left_grid(cur_left.size(), temporal.search_radius_px, [&](std::size_t a) { return cur_left[a].pos; });
  std::vector<std::int32_t> forward(prev.size(), -1);
  for (std::size_t j = 0; j < prev.size(); ++j) {
    if (!predicted[j].valid) continue;
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t ab = -1;
    left_grid.near(predicted[j].left, [&](std::int32_t a) {
      const FeaturePoint& f = cur_left[static_cast<std::size_t>(a)];
      if ((f.pos - predicted[j].left).squaredNorm() > r2) return;
      const double s = descriptor_score(prev[j].desc_left, f.desc);
      if (s > best || (s == best && a < ab)) {
        best = s;
        ab = a;
      }
    });
    if (ab >= 0 && best >= temporal.min_zncc) {
      forward[j] = ab;
      ++result.temporal_matches;
    }
  }
  // R(t) -> R(t-dt), then close the loop.
  struct Loop {
    std::int32_t cur = -1;
    double error = std::numeric_limits<double>::infinity();
  };
  std::vector<Loop> best_loop(prev.size());
  const PointGrid right_grid(prev.size(), temporal.search_radius_px, [&](std::size_t j) {
    return predicted[j].valid ? predicted[j].right : Vec2(std::numeric_limits<double>::quiet_NaN(), 0.0);
  });
  for (std::size_t c = 0; c < cur.size(); ++c) {
    double best = -std::numeric_limits<double>::infinity();
    std::int32_t jb = -1;
    right_grid.near(cur[c].right, [&](std::int32_t j) {
      const auto ju = static_cast<std::size_t>(j);
      if ((cur[c].right - predicted[ju].right).squaredNorm() > r2) return;
      const double s = descriptor_score(cur[c].desc_right, prev[ju].desc_right);
      if (s > best || (s == best && j < jb)) {
        best = s;
        jb = j;
      }
    });
    if (jb < 0 || !(best >= temporal.min_zncc)) continue;
    const std::int32_t a = forward[static_cast<std::size_t>(jb)];
    if (a < 0) continue;
    const double err2 = loop_error_sq(cur_left[static_cast<std::size_t>(a)].pos, cur[c].left);
    if (!loop_closes(err2, circular)) continue;
    Loop& l = best_loop[static_cast<std::size_t>(jb)];
    if (err2 < l.error) l = {static_cast<std::int32_t>(c), err2};
  }
  std::vector<std::pair<std::int32_t, std::int32_t>> kept;  // (cur, prev)
  for (std::size_t j = 0; j < prev.size(); ++j) {
    if (best_loop[j].cur >= 0) kept.emplace_back(best_loop[j].cur, static_cast<std::int32_t>(j));
  }
  std::sort(kept.begin(), kept.end());
  result.quads.reserve(kept.size());
  for (const auto& [c, j] : kept) {
    const StereoFeature& sc = cur[static_cast<std::size_t>(c)];
    const QuadMatch q = quad_of(prev[static_cast<std::size_t>(j)], sc.left, sc.right, sc.left_index);
    result.quads.push_back(q);
  }
  return result;
}

}  // namespace esvo::frontend
