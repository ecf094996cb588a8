#pragma once
// Step 1 of the frontend: which corners become features (dedup and bucketing).

#include <cstdint>
#include <vector>

#include "esvo/frontend/frontend_config.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo::frontend {

// Dedup (nothing accepted within dedup_radius_px) and bucketing (at most max_per_bucket accepted per
// bucket_size_px cell). Candidates are offered best first (newest first); the first ones win.
// Allocates only at construction.
class FeatureSelector {
 public:
  FeatureSelector() = default;
  FeatureSelector(SensorSize rect_size, const FeatureConfig& config);
  void clear();
  // False if `p` is within the dedup radius of an accepted point or (with bucketing) its bucket is full.
  [[nodiscard]] bool admits(const Vec2& p, bool bucketing) const noexcept;
  void accept(const Vec2& p);
  [[nodiscard]] std::size_t accepted() const noexcept { return points_.size(); }

 private:
  [[nodiscard]] int cell_of(const Vec2& p, int* cx, int* cy) const noexcept;
  [[nodiscard]] int bucket_of(const Vec2& p) const noexcept;
  SensorSize size_;
  double radius_ = 0.0;
  double cell_px_ = 1.0;
  int cells_x_ = 0, cells_y_ = 0;
  int bucket_px_ = 1;
  int buckets_x_ = 0, buckets_y_ = 0;
  int max_per_bucket_ = 0;
  std::vector<std::int32_t> head_;  // per dedup cell: first accepted point, -1 if none
  std::vector<std::int32_t> next_;  // per accepted point
  std::vector<Vec2> points_;
  std::vector<std::int32_t> touched_;  // dedup cells to reset
  std::vector<std::uint16_t> bucket_count_;
};

}  // namespace esvo::frontend
