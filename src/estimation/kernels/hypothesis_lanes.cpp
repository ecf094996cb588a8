#include "esvo/estimation/hypothesis_lanes.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "esvo/common/isa.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

#define ESVO_LANES_KERNEL "hypothesis_lanes.inc"
#include "isa_builds.inc"

}  // namespace

// The kernel compiled for x86-64-v4 (AVX-512), x86-64-v3 (AVX2) or the baseline, as active_isa() says.
void solve_pose3_lanes(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                       const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept {
  switch (active_isa()) {
    case Isa::Avx512: v4::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out); return;
    case Isa::Avx2: v3::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out); return;
    case Isa::Scalar: break;
  }
  baseline::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out);
}

void solve_pose3_lanes_baseline(std::span<const std::array<const StereoPoint*, 3>> samples,
                                const RectifiedStereoCamera& camera, const SE3& T_init, int max_iterations,
                                double convergence_step, SolverResult* out) noexcept {
  baseline::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out);
}

}  // namespace esvo::estimation
