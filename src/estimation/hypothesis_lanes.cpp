#include "esvo/estimation/hypothesis_lanes.hpp"

#include <cmath>
#include <cstring>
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
#include "hypothesis_lanes.inc"
}  // namespace v4
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
namespace v3 {
#include "hypothesis_lanes.inc"
}  // namespace v3
#pragma GCC pop_options
namespace baseline {
#include "hypothesis_lanes.inc"
}  // namespace baseline

}  // namespace

// The kernel compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) or the baseline (lanes_isa_level, small_solve.hpp).
void solve_pose3_lanes(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                       const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept {
  switch (lanes_isa_level()) {
    case 4: v4::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out); break;
    case 3: v3::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out); break;
    default: baseline::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out); break;
  }
}

void solve_pose3_lanes_baseline(std::span<const std::array<const StereoPoint*, 3>> samples,
                                const RectifiedStereoCamera& camera, const SE3& T_init, int max_iterations,
                                double convergence_step, SolverResult* out) noexcept {
  baseline::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out);
}

}  // namespace esvo::estimation
