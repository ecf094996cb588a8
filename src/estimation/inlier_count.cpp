#include "esvo/estimation/inlier_count.hpp"

#include <algorithm>
#include <cstring>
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

using DoubleX8 = double __attribute__((vector_size(64)));
using MaskX8 = long long __attribute__((vector_size(64)));  // comparison results: -1 (true) or 0 per lane
static_assert(sizeof(DoubleX8) == StereoPointsSoA::kLanes * sizeof(double));

// The lanes of one 8-point block of stereo_residual + is_inlier. The operations and their order are
// those of the scalar code, including Eigen's evaluation of R * X + t in the baseline build (rows 0
// and 1 summed left to right, row 2 as a0 + (a1 + a2); the unit test pins this down bit for bit).
// A lane is an inlier iff z >= kMinProjectionDepthM and both squared errors are below threshold_sq;
// non-finite values fail the comparisons exactly as in the scalar code.
[[gnu::always_inline]] inline std::uint32_t count_impl(const StereoPointsSoA& pts, const RectifiedStereoCamera& cam,
                                                       const Mat3& R, const Vec3& t, double threshold_sq,
                                                       std::uint32_t must_beat) noexcept {
  const auto n = static_cast<std::uint32_t>(pts.size());
  if (n <= must_beat) return 0;
  const std::uint32_t allowed_failures = n - must_beat - 1;
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2);
  const double r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2);
  const double r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  const double t0 = t.x(), t1 = t.y(), t2 = t.z();
  const double f = cam.f, cx = cam.cx, cy = cam.cy, b = cam.baseline_m;
  const double* ax = pts.array(0);
  const double* ay = pts.array(1);
  const double* az = pts.array(2);
  const double* aul = pts.array(3);
  const double* avl = pts.array(4);
  const double* aur = pts.array(5);
  const double* avr = pts.array(6);
  constexpr std::uint32_t kLanes = StereoPointsSoA::kLanes;
  std::uint32_t inliers = 0;
  std::uint32_t failures = 0;
  for (std::uint32_t i = 0; i < n; i += kLanes) {
    DoubleX8 X, Y, Z, ul, vl, ur, vr;
    std::memcpy(&X, ax + i, sizeof X);
    std::memcpy(&Y, ay + i, sizeof Y);
    std::memcpy(&Z, az + i, sizeof Z);
    std::memcpy(&ul, aul + i, sizeof ul);
    std::memcpy(&vl, avl + i, sizeof vl);
    std::memcpy(&ur, aur + i, sizeof ur);
    std::memcpy(&vr, avr + i, sizeof vr);
    const DoubleX8 px = ((r00 * X + r01 * Y) + r02 * Z) + t0;
    const DoubleX8 py = ((r10 * X + r11 * Y) + r12 * Z) + t1;
    const DoubleX8 pz = (r20 * X + (r21 * Y + r22 * Z)) + t2;
    const DoubleX8 inv_z = 1.0 / pz;
    const DoubleX8 xl = px * inv_z;
    const DoubleX8 xr = (px - b) * inv_z;
    const DoubleX8 yn = py * inv_z;
    const DoubleX8 e0 = ul - (f * xl + cx);
    const DoubleX8 e1 = vl - (f * yn + cy);
    const DoubleX8 e2 = ur - (f * xr + cx);
    const DoubleX8 e3 = vr - (f * yn + cy);
    const DoubleX8 el = e0 * e0 + e1 * e1;
    const DoubleX8 er = e2 * e2 + e3 * e3;
    const MaskX8 inl = (pz >= kMinProjectionDepthM) & (el < threshold_sq) & (er < threshold_sq);
    long long minus_count = 0;
    for (std::uint32_t k = 0; k < kLanes; ++k) minus_count += inl[k];
    const auto block_inliers = static_cast<std::uint32_t>(-minus_count);
    inliers += block_inliers;
    failures += std::min(kLanes, n - i) - block_inliers;  // the padding lanes are never inliers
    if (failures > allowed_failures) return inliers;  // inliers <= must_beat here
  }
  return inliers;
}

}  // namespace

// Compiled for AVX-512 CPUs (x86-64-v4) and the baseline, chosen at load time: the same C++ and
// -ffp-contract=off, no fast-math, so every lane computes the same IEEE operations whatever the ISA.
[[gnu::target_clones("arch=x86-64-v4", "default")]]
std::uint32_t count_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::uint32_t must_beat) noexcept {
  return count_impl(points, camera, R, t, threshold_sq, must_beat);
}

std::uint32_t count_inliers_baseline(const StereoPointsSoA& points, const RectifiedStereoCamera& camera,
                                     const Mat3& R, const Vec3& t, double threshold_sq,
                                     std::uint32_t must_beat) noexcept {
  return count_impl(points, camera, R, t, threshold_sq, must_beat);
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
