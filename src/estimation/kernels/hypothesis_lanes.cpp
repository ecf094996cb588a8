// The kernel of solve_pose3_lanes (hypothesis_lanes.hpp): it must equal its plain C++ twin
// solve_pose3_scalar (hypothesis_solve.cpp) bit for bit (tests/unit/estimation_hypothesis_lanes_test.cpp).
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

// The kernel at active_isa(); Isa::Scalar: the twin (hypothesis_solve.cpp).
void solve_pose3_lanes(std::span<const std::array<const StereoPoint*, 3>> samples, const RectifiedStereoCamera& camera,
                       const SE3& T_init, int max_iterations, double convergence_step, SolverResult* out) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      v4::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out);
      return;
    case Isa::Avx2:
      v3::solve_impl(samples, camera, T_init, max_iterations, convergence_step, out);
      return;
    case Isa::Scalar:
      break;
  }
  solve_pose3_scalar(samples, camera, T_init, max_iterations, convergence_step, out);
}

}  // namespace esvo::estimation
