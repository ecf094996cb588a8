#include "esvo/estimation/inlier_count.hpp"

#include <algorithm>
#include <limits>

#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {

void StereoPointsSoA::assign(std::span<const StereoPoint> points) {
  size_ = points.size();
  stride_ = (size_ + kLanes - 1) / kLanes * kLanes;
  // Padding: NaN coordinates, so that p = R X + t is NaN under any pose: never projects, never an inlier.
  data_.assign(kArrays * stride_, std::numeric_limits<double>::quiet_NaN());
  double* a = data_.data();
  for (std::size_t i = 0; i < size_; ++i) {
    const StereoPoint& p = points[i];
    a[i] = p.X_prev.x();
    a[stride_ + i] = p.X_prev.y();
    a[2 * stride_ + i] = p.X_prev.z();
    for (std::size_t k = 0; k < 4; ++k) a[(3 + k) * stride_ + i] = p.obs_cur(static_cast<Eigen::Index>(k));
  }
}

std::uint32_t count_inliers_scalar(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera,
                                   const Mat3& R, const Vec3& t, double threshold_sq,
                                   std::uint32_t must_beat) noexcept {
  const auto n = static_cast<std::uint32_t>(points.size());
  if (n <= must_beat) return 0;
  const std::uint32_t allowed_failures = n - must_beat - 1;
  std::uint32_t inliers = 0;
  std::uint32_t failures = 0;
  Vec4 r;
  for (const StereoPoint& point : points) {
    if (stereo_residual(camera, R, t, point, &r) && is_inlier(r, threshold_sq)) {
      ++inliers;
    } else if (++failures > allowed_failures) {
      return inliers;  // inliers <= must_beat here
    }
  }
  return inliers;
}

}  // namespace esvo::estimation
