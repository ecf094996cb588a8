// The kernels of refine_lk_strided (lk.hpp): lk.inc compiled for x86-64-v4 and x86-64-v3 (the same C++
// under -ffp-contract=off, no fast-math: only the instruction selection differs); each must equal
// refine_lk_strided_scalar (subpixel.cpp) bit for bit (tests/unit/frontend_kernels_test.cpp). The pragma
// rather than a target attribute: GCC lowers generic vector operations of an inlined helper for the
// helper's own (baseline) target.
#include "../lk.hpp"

#include <array>
#include <cmath>
#include <cstring>

#include "esvo/common/isa.hpp"

namespace esvo::frontend {
namespace {

#pragma GCC push_options
#pragma GCC target("arch=x86-64-v4")
namespace v4 {
#include "lk.inc"
}  // namespace v4
#pragma GCC pop_options
#pragma GCC push_options
#pragma GCC target("arch=x86-64-v3")
namespace v3 {
#include "lk.inc"
}  // namespace v3
#pragma GCC pop_options

}  // namespace

bool refine_lk_strided(const Descriptor& desc, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0,
                       int r0, bool two_d, Vec2* shift, int max_iterations, double min_step_px) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return v4::refine_impl(desc, block, stride, cols, rows, q0, r0, two_d, shift, max_iterations, min_step_px);
    case Isa::Avx2:
      return v3::refine_impl(desc, block, stride, cols, rows, q0, r0, two_d, shift, max_iterations, min_step_px);
    case Isa::Scalar:
      break;
  }
  return refine_lk_strided_scalar(desc, block, stride, cols, rows, q0, r0, two_d, shift, max_iterations, min_step_px);
}

}  // namespace esvo::frontend
