// The kernels of lk_sums (lk_sums.hpp): lk_sums_scalar compiled for each level, where the compiler
// vectorises its interleaved partial sums without reordering them (no fast-math, -ffp-contract=off),
// so each must equal lk_sums_scalar bit for bit (tests/unit/frontend_kernels_test.cpp).
#include "../lk_sums.hpp"

#include "esvo/common/isa.hpp"

namespace esvo::frontend {
namespace {

[[ESVO_TARGET_AVX512]] void lk_sums_avx512(const float* tl, std::ptrdiff_t stride, double fx, double fy, bool lower,
                                           const double* d, const double* mask, LkSums* out) noexcept {
  lk_sums_scalar(tl, stride, fx, fy, lower, d, mask, out);
}

[[ESVO_TARGET_AVX2]] void lk_sums_avx2(const float* tl, std::ptrdiff_t stride, double fx, double fy, bool lower,
                                       const double* d, const double* mask, LkSums* out) noexcept {
  lk_sums_scalar(tl, stride, fx, fy, lower, d, mask, out);
}

}  // namespace

void lk_sums(const float* tl, std::ptrdiff_t stride, double fx, double fy, bool lower, const double* d,
             const double* mask, LkSums* out) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return lk_sums_avx512(tl, stride, fx, fy, lower, d, mask, out);
    case Isa::Avx2:
      return lk_sums_avx2(tl, stride, fx, fy, lower, d, mask, out);
    case Isa::Scalar:
      break;
  }
  lk_sums_scalar(tl, stride, fx, fy, lower, d, mask, out);
}

}  // namespace esvo::frontend
