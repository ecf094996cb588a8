// The kernels of joint_reduced_system, ldlt_inverse3_lanes and joint_back_substitute (joint_lanes.hpp):
// each must equal its plain C++ twin (joint_reduced_system_scalar, ldlt_inverse3,
// joint_back_substitute_scalar) bit for bit (tests/unit/estimation_joint_lanes_test.cpp).
#include "esvo/estimation/joint_lanes.hpp"

#include <algorithm>
#include <limits>

#include "esvo/common/isa.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

#define ESVO_LANES_KERNEL "joint_lanes.inc"
#include "isa_builds.inc"

}  // namespace

// The kernels at active_isa(); Isa::Scalar: the twins (joint_step.cpp, ldlt_inverse3).
bool joint_reduced_system(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                          const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t, JointBlocks* blocks,
                          Mat6* S, Vec6* g) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::reduced_impl(points, X, camera, R, t, blocks, S, g);
    case Isa::Avx2:
      return v3::reduced_impl(points, X, camera, R, t, blocks, S, g);
    case Isa::Scalar:
      break;
  }
  return joint_reduced_system_scalar(points, X, camera, R, t, blocks, S, g);
}

void ldlt_inverse3_lanes(std::span<const Mat3> A, Mat3* inverse, bool* ok) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      v4::ldlt_lanes_impl(A, inverse, ok);
      return;
    case Isa::Avx2:
      v3::ldlt_lanes_impl(A, inverse, ok);
      return;
    case Isa::Scalar:
      break;
  }
  for (std::size_t k = 0; k < A.size(); ++k) ok[k] = ldlt_inverse3(A[k], &inverse[k]);
}

void joint_back_substitute(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  switch (active_isa()) {
    case Isa::Avx512:
      v4::back_substitute_impl(blocks, delta, dX);
      return;
    case Isa::Avx2:
      v3::back_substitute_impl(blocks, delta, dX);
      return;
    case Isa::Scalar:
      break;
  }
  joint_back_substitute_scalar(blocks, delta, dX);
}

}  // namespace esvo::estimation
