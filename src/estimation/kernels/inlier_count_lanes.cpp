#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <limits>

// The kernels of count_inliers / collect_inliers (inlier_count.hpp): each must equal its plain C++ twin
// count_inliers_scalar / collect_inliers_scalar (inlier_count.cpp) bit for bit
// (tests/unit/estimation_inlier_count_test.cpp).
#include "esvo/common/isa.hpp"
#include "esvo/estimation/inlier_count.hpp"

namespace esvo::estimation {

namespace {

#define ESVO_LANES_KERNEL "inlier_count_lanes.inc"
#include "isa_builds.inc"

}  // namespace

// The kernels at active_isa(); Isa::Scalar: the twins (inlier_count.cpp).
std::uint32_t count_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::uint32_t must_beat) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::count_impl(points, camera, R, t, threshold_sq, must_beat);
    case Isa::Avx2:
      return v3::count_impl(points, camera, R, t, threshold_sq, must_beat);
    case Isa::Scalar:
      break;
  }
  return count_inliers_scalar(points, camera, R, t, threshold_sq, must_beat);
}

void collect_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                     double threshold_sq, std::vector<std::uint32_t>* out) {
  switch (active_isa()) {
    case Isa::Avx512:
      v4::collect_impl(points, camera, R, t, threshold_sq, out);
      return;
    case Isa::Avx2:
      v3::collect_impl(points, camera, R, t, threshold_sq, out);
      return;
    case Isa::Scalar:
      break;
  }
  collect_inliers_scalar(points, camera, R, t, threshold_sq, out);
}

}  // namespace esvo::estimation
