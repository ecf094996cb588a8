// The kernels of accumulate_lanes, cost_lanes and joint_cost_lanes (pose_lanes.hpp): each must equal its
// plain C++ twin (accumulate_scalar, cost_scalar, joint_cost_scalar in pose_sums.cpp) bit for bit
// (tests/unit/estimation_pose_lanes_test.cpp).
#include "esvo/estimation/pose_lanes.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "esvo/common/isa.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

#define ESVO_LANES_KERNEL "pose_lanes.inc"
#include "isa_builds.inc"

}  // namespace

// The kernels at active_isa(); Isa::Scalar: the twins (pose_sums.cpp).
double accumulate_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                        const Vec3& t, Mat6* H, Vec6* b) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::accumulate_impl(points, camera, R, t, H, b);
    case Isa::Avx2:
      return v3::accumulate_impl(points, camera, R, t, H, b);
    case Isa::Scalar:
      break;
  }
  return accumulate_scalar(points, camera, R, t, H, b);
}

double cost_lanes(std::span<const StereoPoint> points, const RectifiedStereoCamera& camera, const Mat3& R,
                  const Vec3& t) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::cost_impl(points, camera, R, t);
    case Isa::Avx2:
      return v3::cost_impl(points, camera, R, t);
    case Isa::Scalar:
      break;
  }
  return cost_scalar(points, camera, R, t);
}

double joint_cost_lanes(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                        const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::joint_cost_impl(points, X, camera, R, t);
    case Isa::Avx2:
      return v3::joint_cost_impl(points, X, camera, R, t);
    case Isa::Scalar:
      break;
  }
  return joint_cost_scalar(points, X, camera, R, t);
}

}  // namespace esvo::estimation
