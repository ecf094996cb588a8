#include "esvo/frontend/feature_selector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "esvo/common/check.hpp"

namespace esvo::frontend {

FeatureSelector::FeatureSelector(SensorSize rect_size, const FeatureConfig& config)
    : size_(rect_size),
      radius_(config.dedup_radius_px),
      cell_px_(std::max(1.0, config.dedup_radius_px)),
      bucket_px_(config.bucket_size_px),
      max_per_bucket_(config.max_per_bucket) {
  ESVO_CHECK(rect_size.width_px > 0 && rect_size.height_px > 0) << "empty rectified image";
  ESVO_CHECK(bucket_px_ > 0 && max_per_bucket_ > 0) << "bucketing " << bucket_px_ << " " << max_per_bucket_;
  cells_x_ = static_cast<int>(std::ceil(rect_size.width_px / cell_px_)) + 1;
  cells_y_ = static_cast<int>(std::ceil(rect_size.height_px / cell_px_)) + 1;
  head_.assign(static_cast<std::size_t>(cells_x_) * static_cast<std::size_t>(cells_y_), -1);
  buckets_x_ = (rect_size.width_px + bucket_px_ - 1) / bucket_px_;
  buckets_y_ = (rect_size.height_px + bucket_px_ - 1) / bucket_px_;
  bucket_count_.assign(static_cast<std::size_t>(buckets_x_) * static_cast<std::size_t>(buckets_y_), 0);
}

void FeatureSelector::clear() {
  for (const std::int32_t c : touched_) head_[static_cast<std::size_t>(c)] = -1;
  touched_.clear();
  next_.clear();
  points_.clear();
  std::fill(bucket_count_.begin(), bucket_count_.end(), std::uint16_t{0});
}

int FeatureSelector::cell_of(const Vec2& p, int* cx, int* cy) const noexcept {
  *cx = std::clamp(static_cast<int>(std::floor(p.x() / cell_px_)), 0, cells_x_ - 1);
  *cy = std::clamp(static_cast<int>(std::floor(p.y() / cell_px_)), 0, cells_y_ - 1);
  return *cy * cells_x_ + *cx;
}

int FeatureSelector::bucket_of(const Vec2& p) const noexcept {
  const int bx = std::clamp(static_cast<int>(std::floor(p.x() / bucket_px_)), 0, buckets_x_ - 1);
  const int by = std::clamp(static_cast<int>(std::floor(p.y() / bucket_px_)), 0, buckets_y_ - 1);
  return by * buckets_x_ + bx;
}

bool FeatureSelector::admits(const Vec2& p, bool bucketing) const noexcept {
  if (bucketing && bucket_count_[static_cast<std::size_t>(bucket_of(p))] >= max_per_bucket_) return false;
  if (radius_ <= 0.0) return true;
  int cx = 0, cy = 0;
  (void)cell_of(p, &cx, &cy);
  const double r2 = radius_ * radius_;
  for (int y = std::max(0, cy - 1); y <= std::min(cells_y_ - 1, cy + 1); ++y) {
    for (int x = std::max(0, cx - 1); x <= std::min(cells_x_ - 1, cx + 1); ++x) {
      for (std::int32_t i = head_[static_cast<std::size_t>(y * cells_x_ + x)]; i >= 0;
           i = next_[static_cast<std::size_t>(i)]) {
        if ((points_[static_cast<std::size_t>(i)] - p).squaredNorm() <= r2) return false;
      }
    }
  }
  return true;
}

void FeatureSelector::accept(const Vec2& p) {
  auto& count = bucket_count_[static_cast<std::size_t>(bucket_of(p))];
  if (count < std::numeric_limits<std::uint16_t>::max()) ++count;
  int cx = 0, cy = 0;
  const int cell = cell_of(p, &cx, &cy);
  auto& head = head_[static_cast<std::size_t>(cell)];
  if (head < 0) touched_.push_back(cell);
  next_.push_back(head);
  head = static_cast<std::int32_t>(points_.size());
  points_.push_back(p);
}

}  // namespace esvo::frontend
