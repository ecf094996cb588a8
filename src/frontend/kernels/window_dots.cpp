// The kernels of window_dots (zncc.hpp): each must equal window_dots_scalar (zncc.hpp) bit for bit
// (tests/unit/frontend_kernels_test.cpp).
#include <immintrin.h>

#include <algorithm>
#include <cstring>
#include <type_traits>

#include "../zncc.hpp"
#include "esvo/common/isa.hpp"

namespace esvo::frontend {
namespace {

// 8 windows per vector, each lane doing exactly the float operations of window_dots_scalar in its
// order (no FMA: -ffp-contract=off); the windows past the last full vector go to window_dots_scalar.
using FloatX8 = float __attribute__((vector_size(32)));

[[gnu::always_inline]] inline void window_dots_x8(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                                  float* out) noexcept {
  constexpr int kW = 8;
  constexpr int kBlock = 4;  // independent accumulators (the sums are latency-bound)
  int k = 0;
  auto run = [&](auto count) {
    constexpr int kVectors = decltype(count)::value;
    FloatX8 acc[kVectors];
    for (int a = 0; a < kVectors; ++a) acc[a] = FloatX8{};
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * stride + k;
      for (int q = 0; q < kPatchSide; ++q) {
        const float dq = d[r * kPatchSide + q];
        for (int a = 0; a < kVectors; ++a) {
          FloatX8 x;
          std::memcpy(&x, row + q + a * kW, sizeof x);
          acc[a] += dq * x;
        }
      }
    }
    std::memcpy(out + k, acc, sizeof acc);
    k += kVectors * kW;
  };
  while (k + kBlock * kW <= n) run(std::integral_constant<int, kBlock>{});
  while (k + kW <= n) run(std::integral_constant<int, 1>{});
  window_dots_scalar(d, tl + k, stride, n - k, out + k);
}

// 8 lanes (the AVX2 level).
[[ESVO_TARGET_AVX2]] void window_dots_avx2(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                           float* out) noexcept {
  window_dots_x8(d, tl, stride, n, out);
}

// 16 lanes (the AVX-512 level), the last vector of a row masked (its lanes past n load 0 and are not
// stored; masked loads do not fault), so that no window is left to a scalar tail. Each lane: the float
// operations of window_dots_scalar in its order.
template <int kVectors>
[[ESVO_TARGET_AVX512, gnu::always_inline]] inline void window_dots_avx512_run(const float* d, const float* tl,
                                                                              std::ptrdiff_t stride, int n,
                                                                              float* out) noexcept {
  __m512 acc[kVectors];
  __mmask16 mask[kVectors];
  for (int a = 0; a < kVectors; ++a) {
    acc[a] = _mm512_setzero_ps();
    const int lanes = std::min(16, n - 16 * a);
    mask[a] = lanes >= 16 ? static_cast<__mmask16>(0xFFFF) : static_cast<__mmask16>((1U << lanes) - 1U);
  }
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = tl + r * stride;
    for (int q = 0; q < kPatchSide; ++q) {
      const __m512 dq = _mm512_set1_ps(d[r * kPatchSide + q]);
      for (int a = 0; a < kVectors; ++a) {
        acc[a] = _mm512_add_ps(acc[a], _mm512_mul_ps(dq, _mm512_maskz_loadu_ps(mask[a], row + q + 16 * a)));
      }
    }
  }
  for (int a = 0; a < kVectors; ++a) _mm512_mask_storeu_ps(out + 16 * a, mask[a], acc[a]);
}

[[ESVO_TARGET_AVX512]] void window_dots_avx512(const float* d, const float* tl, std::ptrdiff_t stride, int n,
                                               float* out) noexcept {
  int k = 0;
  for (; n - k > 48; k += 64) window_dots_avx512_run<4>(d, tl + k, stride, n - k, out + k);
  const int rest = n - k;
  if (rest > 32) {
    window_dots_avx512_run<3>(d, tl + k, stride, rest, out + k);
  } else if (rest > 16) {
    window_dots_avx512_run<2>(d, tl + k, stride, rest, out + k);
  } else if (rest > 0) {
    window_dots_avx512_run<1>(d, tl + k, stride, rest, out + k);
  }
}

}  // namespace

void window_dots(const float* d, const float* tl, std::ptrdiff_t stride, int n, float* out) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return window_dots_avx512(d, tl, stride, n, out);
    case Isa::Avx2:
      return window_dots_avx2(d, tl, stride, n, out);
    case Isa::Scalar:
      break;
  }
  window_dots_scalar(d, tl, stride, n, out);
}

}  // namespace esvo::frontend
