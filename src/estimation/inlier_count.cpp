#include "esvo/estimation/inlier_count.hpp"

#include <algorithm>
#include <limits>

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

// Point i of the SoA: p = R X + t (rows 0 and 1 summed left to right, row 2 as a0 + (a1 + a2)), both
// views' squared reprojection errors, an inlier iff z >= kMinProjectionDepthM and both are below
// threshold_sq (false for anything non-finite, the NaN padding included).
bool soa_inlier(const StereoPointsSoA& pts, std::size_t i, const RectifiedStereoCamera& cam, const Mat3& R,
                const Vec3& t, double threshold_sq) noexcept {
  const double X = pts.array(0)[i], Y = pts.array(1)[i], Z = pts.array(2)[i];
  const double px = ((R(0, 0) * X + R(0, 1) * Y) + R(0, 2) * Z) + t.x();
  const double py = ((R(1, 0) * X + R(1, 1) * Y) + R(1, 2) * Z) + t.y();
  const double pz = (R(2, 0) * X + (R(2, 1) * Y + R(2, 2) * Z)) + t.z();
  const double inv_z = 1.0 / pz;
  const double xl = px * inv_z;
  const double xr = (px - cam.baseline_m) * inv_z;
  const double yn = py * inv_z;
  const double e0 = pts.array(3)[i] - (cam.f * xl + cam.cx);
  const double e1 = pts.array(4)[i] - (cam.f * yn + cam.cy);
  const double e2 = pts.array(5)[i] - (cam.f * xr + cam.cx);
  const double e3 = pts.array(6)[i] - (cam.f * yn + cam.cy);
  const double el = e0 * e0 + e1 * e1;
  const double er = e2 * e2 + e3 * e3;
  return (pz >= kMinProjectionDepthM) & (el < threshold_sq) & (er < threshold_sq);
}

}  // namespace

std::uint32_t count_inliers_scalar(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                                   const Vec3& t, double threshold_sq, std::uint32_t must_beat) noexcept {
  const auto n = static_cast<std::uint32_t>(points.size());
  if (n <= must_beat) return 0;
  const std::uint32_t allowed_failures = n - must_beat - 1;
  constexpr auto kLanes = static_cast<std::uint32_t>(StereoPointsSoA::kLanes);
  std::uint32_t inliers = 0;
  std::uint32_t failures = 0;
  for (std::uint32_t i = 0; i < n; i += kLanes) {  // the early exit is tested per block of kLanes points
    const std::uint32_t end = std::min(n, i + kLanes);
    for (std::uint32_t k = i; k < end; ++k) {
      if (soa_inlier(points, k, camera, R, t, threshold_sq)) {
        ++inliers;
      } else {
        ++failures;
      }
    }
    if (failures > allowed_failures) return inliers;  // inliers <= must_beat here
  }
  return inliers;
}

void collect_inliers_scalar(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::vector<std::uint32_t>* out) {
  out->clear();
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (soa_inlier(points, i, camera, R, t, threshold_sq)) out->push_back(static_cast<std::uint32_t>(i));
  }
}

}  // namespace esvo::estimation
