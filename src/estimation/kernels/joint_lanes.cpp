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

// The kernels compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) or the baseline, as active_isa() says.
bool joint_reduced_system(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                          const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t, JointBlocks* blocks,
                          Mat6* S, Vec6* g) noexcept {
  switch (active_isa()) {
    case Isa::Avx512: return v4::reduced_impl(points, X, camera, R, t, blocks, S, g);
    case Isa::Avx2: return v3::reduced_impl(points, X, camera, R, t, blocks, S, g);
    case Isa::Scalar: break;
  }
  return baseline::reduced_impl(points, X, camera, R, t, blocks, S, g);
}

bool joint_reduced_system_baseline(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                   const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                                   JointBlocks* blocks, Mat6* S, Vec6* g) noexcept {
  return baseline::reduced_impl(points, X, camera, R, t, blocks, S, g);
}

void ldlt_inverse3_lanes(std::span<const Mat3> A, Mat3* inverse, bool* ok) noexcept {
  switch (active_isa()) {
    case Isa::Avx512: v4::ldlt_lanes_impl(A, inverse, ok); return;
    case Isa::Avx2: v3::ldlt_lanes_impl(A, inverse, ok); return;
    case Isa::Scalar: break;
  }
  baseline::ldlt_lanes_impl(A, inverse, ok);
}

void joint_back_substitute(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  switch (active_isa()) {
    case Isa::Avx512: v4::back_substitute_impl(blocks, delta, dX); return;
    case Isa::Avx2: v3::back_substitute_impl(blocks, delta, dX); return;
    case Isa::Scalar: break;
  }
  baseline::back_substitute_impl(blocks, delta, dX);
}

void joint_back_substitute_baseline(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  baseline::back_substitute_impl(blocks, delta, dX);
}

}  // namespace esvo::estimation
