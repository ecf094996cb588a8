// The kernels of box3_rows and window_stats (surface_rows.hpp): box3_rows_scalar and
// window_stats_scalar compiled for each level (AVX-512: 16 floats or 8 doubles per vector), each
// operation and its order kept (no fast-math, -ffp-contract=off), so each must equal its twin bit for
// bit (tests/unit/frontend_kernels_test.cpp).
#include "../surface_rows.hpp"

#include "esvo/common/isa.hpp"

namespace esvo::frontend::detail {
namespace {

[[ESVO_TARGET_AVX512]] void box3_rows_avx512(const float* tau, int w, int u_beg, int u_end, int v_beg, int v_end,
                                             float* value) noexcept {
  box3_rows_scalar(tau, w, u_beg, u_end, v_beg, v_end, value);
}
[[ESVO_TARGET_AVX2]] void box3_rows_avx2(const float* tau, int w, int u_beg, int u_end, int v_beg, int v_end,
                                         float* value) noexcept {
  box3_rows_scalar(tau, w, u_beg, u_end, v_beg, v_end, value);
}

[[ESVO_TARGET_AVX512]] void window_stats_avx512(const float* value, int w, int u_beg, int u_end, int v_beg, int v_end,
                                                double* hsum, double* hsq, double* mean, double* ss) noexcept {
  window_stats_scalar(value, w, u_beg, u_end, v_beg, v_end, hsum, hsq, mean, ss);
}
[[ESVO_TARGET_AVX2]] void window_stats_avx2(const float* value, int w, int u_beg, int u_end, int v_beg, int v_end,
                                            double* hsum, double* hsq, double* mean, double* ss) noexcept {
  window_stats_scalar(value, w, u_beg, u_end, v_beg, v_end, hsum, hsq, mean, ss);
}

}  // namespace

void box3_rows(const float* tau, int w, int u_beg, int u_end, int v_beg, int v_end, float* value) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return box3_rows_avx512(tau, w, u_beg, u_end, v_beg, v_end, value);
    case Isa::Avx2:
      return box3_rows_avx2(tau, w, u_beg, u_end, v_beg, v_end, value);
    case Isa::Scalar:
      break;
  }
  box3_rows_scalar(tau, w, u_beg, u_end, v_beg, v_end, value);
}

void window_stats(const float* value, int w, int u_beg, int u_end, int v_beg, int v_end, double* hsum, double* hsq,
                  double* mean, double* ss) noexcept {
  switch (active_isa()) {
    case Isa::Avx512:
      return window_stats_avx512(value, w, u_beg, u_end, v_beg, v_end, hsum, hsq, mean, ss);
    case Isa::Avx2:
      return window_stats_avx2(value, w, u_beg, u_end, v_beg, v_end, hsum, hsq, mean, ss);
    case Isa::Scalar:
      break;
  }
  window_stats_scalar(value, w, u_beg, u_end, v_beg, v_end, hsum, hsq, mean, ss);
}

}  // namespace esvo::frontend::detail
