#include "zncc.hpp"

namespace esvo::frontend {

void window_dots_scalar(const float* d, const float* tl, std::ptrdiff_t stride, int n, float* out) noexcept {
  for (int k = 0; k < n; ++k) {
    float dot = 0.0F;
    for (int r = 0; r < kPatchSide; ++r) {
      const float* row = tl + r * stride + k;
      for (int q = 0; q < kPatchSide; ++q) dot += d[r * kPatchSide + q] * row[q];
    }
    out[k] = dot;
  }
}

bool row_candidates_scalar(const float* dots, const double* mean, const double* ss, double bb, double dsum, int n,
                           std::uint8_t* group) noexcept {
  bool any = false;
  for (int k = 0; k < n; ++k) {
    const double num = static_cast<double>(dots[k]) - mean[k] * dsum;
    const bool c = (ss[k] > kFlatWindowSs) & (num > 0.0) & (num * num > bb * ss[k]);
    group[static_cast<std::size_t>(k / 4)] |= static_cast<std::uint8_t>(c ? 1 << (k % 4) : 0);
    any = any || c;
  }
  return any;
}

}  // namespace esvo::frontend
