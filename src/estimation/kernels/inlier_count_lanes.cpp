#include <algorithm>
#include <cstring>
#include <immintrin.h>
#include <limits>

#include "esvo/common/isa.hpp"
#include "esvo/estimation/inlier_count.hpp"

namespace esvo::estimation {

namespace {

#define ESVO_LANES_KERNEL "inlier_count_lanes.inc"
#include "isa_builds.inc"

}  // namespace

// The kernel compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) or the baseline, as active_isa() says.
std::uint32_t count_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::uint32_t must_beat) noexcept {
  switch (active_isa()) {
    case Isa::Avx512: return v4::count_impl(points, camera, R, t, threshold_sq, must_beat);
    case Isa::Avx2: return v3::count_impl(points, camera, R, t, threshold_sq, must_beat);
    case Isa::Scalar: break;
  }
  return baseline::count_impl(points, camera, R, t, threshold_sq, must_beat);
}

void collect_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                     double threshold_sq, std::vector<std::uint32_t>* out) {
  switch (active_isa()) {
    case Isa::Avx512: v4::collect_impl(points, camera, R, t, threshold_sq, out); return;
    case Isa::Avx2: v3::collect_impl(points, camera, R, t, threshold_sq, out); return;
    case Isa::Scalar: break;
  }
  baseline::collect_impl(points, camera, R, t, threshold_sq, out);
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

}  // namespace esvo::estimation
