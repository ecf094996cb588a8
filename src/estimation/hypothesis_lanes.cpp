#include "esvo/estimation/hypothesis_lanes.hpp"

#include <cmath>
#include <cstring>
#include <limits>

#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

#define ESVO_LANES_KERNEL "hypothesis_lanes.inc"
#include "lanes_isa.inc"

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
