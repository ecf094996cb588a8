#include "esvo/estimation/inlier_count.hpp"

#include <algorithm>
#include <cstring>
#include <immintrin.h>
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

namespace {

#define ESVO_LANES_KERNEL "inlier_count_lanes.inc"
#include "lanes_isa.inc"

}  // namespace

// The kernel compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) or the baseline (lanes_isa_level, small_solve.hpp).
std::uint32_t count_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::uint32_t must_beat) noexcept {
  switch (lanes_isa_level()) {
    case 4: return v4::count_impl(points, camera, R, t, threshold_sq, must_beat);
    case 3: return v3::count_impl(points, camera, R, t, threshold_sq, must_beat);
    default: return baseline::count_impl(points, camera, R, t, threshold_sq, must_beat);
  }
}

void collect_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                     double threshold_sq, std::vector<std::uint32_t>* out) {
  switch (lanes_isa_level()) {
    case 4: v4::collect_impl(points, camera, R, t, threshold_sq, out); break;
    case 3: v3::collect_impl(points, camera, R, t, threshold_sq, out); break;
    default: baseline::collect_impl(points, camera, R, t, threshold_sq, out); break;
  }
}

void collect_inliers_baseline(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                              const Vec3& t, double threshold_sq, std::vector<std::uint32_t>* out) {
  baseline::collect_impl(points, camera, R, t, threshold_sq, out);
}

std::uint32_t count_inliers_baseline(const StereoPointsSoA& points, const RectifiedStereoCamera& camera,
                                     const Mat3& R, const Vec3& t, double threshold_sq,
                                     std::uint32_t must_beat) noexcept {
  return baseline::count_impl(points, camera, R, t, threshold_sq, must_beat);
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
