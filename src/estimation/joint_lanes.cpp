#include "esvo/estimation/joint_lanes.hpp"

#include <algorithm>
#include <limits>

#include "esvo/estimation/small_solve.hpp"

// The helpers below take and return 64-byte vectors by value; they are always inlined, so the
// (pre-AVX-512) calling convention GCC warns about never applies.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace esvo::estimation {
namespace {

#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
namespace v4 {
#include "joint_lanes.inc"
}  // namespace v4
#pragma GCC pop_options
namespace baseline {
#include "joint_lanes.inc"
}  // namespace baseline

// Layout of JointBlocks::data, for the back substitution (the same in both builds).
constexpr std::size_t kLanes = 8;
constexpr std::size_t kHi = 0;
constexpr std::size_t kHpX = 9;
constexpr std::size_t kBX = 27;
constexpr std::size_t kBlock = 30;

}  // namespace

// The kernels compiled for x86-64-v4 (AVX-512) or the baseline (cpu_has_x86_64_v4, small_solve.hpp).
bool joint_reduced_system(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                          const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t, JointBlocks* blocks,
                          Mat6* S, Vec6* g) noexcept {
  if (cpu_has_x86_64_v4()) return v4::reduced_impl(points, X, camera, R, t, blocks, S, g);
  return baseline::reduced_impl(points, X, camera, R, t, blocks, S, g);
}

bool joint_reduced_system_baseline(std::span<const StereoPoint> points, const std::vector<Vec3>& X,
                                   const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                                   JointBlocks* blocks, Mat6* S, Vec6* g) noexcept {
  return baseline::reduced_impl(points, X, camera, R, t, blocks, S, g);
}

void ldlt_inverse3_lanes(std::span<const Mat3> A, Mat3* inverse, bool* ok) noexcept {
  if (cpu_has_x86_64_v4()) {
    v4::ldlt_lanes_impl(A, inverse, ok);
  } else {
    baseline::ldlt_lanes_impl(A, inverse, ok);
  }
}

void joint_back_substitute(const JointBlocks& blocks, const Vec6& delta, std::vector<Vec3>* dX) {
  dX->resize(blocks.points);
  for (std::size_t i = 0; i < blocks.points; ++i) {
    const double* blk = blocks.data.data() + (i / kLanes) * kBlock * kLanes + i % kLanes;
    auto at = [&](std::size_t slot) { return blk[slot * kLanes]; };
    // y = b_X - H_δXᵀ δ (Eigen: an inner dimension of 6 as (t0 + (t2 + t4)) + (t1 + (t3 + t5))),
    // ΔX = H_XX⁻¹ y (Mat3 * Vec3).
    double y[3];
    for (std::size_t c = 0; c < 3; ++c) {
      double tk[6];
      for (std::size_t k = 0; k < 6; ++k) tk[k] = at(kHpX + k * 3 + c) * delta(static_cast<Eigen::Index>(k));
      y[c] = at(kBX + c) - ((tk[0] + (tk[2] + tk[4])) + (tk[1] + (tk[3] + tk[5])));
    }
    Vec3& out = (*dX)[i];
    out(0) = (at(kHi + 0) * y[0] + at(kHi + 1) * y[1]) + at(kHi + 2) * y[2];
    out(1) = (at(kHi + 3) * y[0] + at(kHi + 4) * y[1]) + at(kHi + 5) * y[2];
    out(2) = at(kHi + 6) * y[0] + (at(kHi + 7) * y[1] + at(kHi + 8) * y[2]);
  }
}

}  // namespace esvo::estimation
