#include "esvo/io/mvsec_convert.hpp"

#include <cmath>

#include "esvo/common/isa.hpp"

namespace esvo::io::detail {
namespace {

// std::llround (halves away from zero) for finite |v| < 2^63, inline: the truncation and
// v - truncation are exact in double, so is the comparison with 0.5.
inline std::int64_t round_half_away(double v) noexcept {
  const auto t = static_cast<std::int64_t>(v);
  const double frac = v - static_cast<double>(t);
  return t + (frac >= 0.5 ? 1 : 0) - (frac <= -0.5 ? 1 : 0);
}

}  // namespace

std::size_t convert_mvsec_rows_scalar(const double* r, std::size_t begin, std::size_t n, double w, double h,
                                      std::int64_t* t_out, std::uint16_t* x_out, std::uint16_t* y_out,
                                      std::int8_t* p_out) noexcept {
  r += 4 * begin;
  for (std::size_t k = begin; k < n; ++k, r += 4) {
    const double x = r[0], y = r[1], t = r[2], p = r[3];
    if (!(x >= 0.0 && x < w && y >= 0.0 && y < h && std::abs(t) < kMvsecMaxAbsSeconds && !std::isnan(p))) [[unlikely]] {
      return k;
    }
    const auto xi = static_cast<std::uint16_t>(x);
    const auto yi = static_cast<std::uint16_t>(y);
    if (xi != x || yi != y) [[unlikely]]
      return k;
    t_out[k] = round_half_away(t * 1e6);
    x_out[k] = xi;
    y_out[k] = yi;
    p_out[k] = p > 0.0 ? std::int8_t{1} : std::int8_t{-1};
  }
  return n;
}

std::size_t convert_mvsec_rows(const double* rows, std::size_t n, SensorSize sensor, std::int64_t* t_us,
                               std::uint16_t* x, std::uint16_t* y, std::int8_t* polarity) noexcept {
  const double w = sensor.width_px;
  const double h = sensor.height_px;
  const std::size_t done =
      active_isa() >= Isa::Avx512 ? convert_mvsec_rows_avx512(rows, n, w, h, t_us, x, y, polarity) : 0;
  return convert_mvsec_rows_scalar(rows, done, n, w, h, t_us, x, y, polarity);
}

}  // namespace esvo::io::detail
