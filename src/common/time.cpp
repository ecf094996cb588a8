#include "esvo/common/time.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "esvo/common/error.hpp"

namespace esvo {

std::int64_t seconds_to_us(double t_s) {
  if (!std::isfinite(t_s)) throw DataError(fmt::format("timestamp {} s is not finite", t_s));
  const double us = t_s * 1e6;
  if (std::fabs(us) > 9.0e18) throw DataError(fmt::format("timestamp {} s is out of the int64 µs range", t_s));
  return std::llround(us);
}

std::string format_us_as_seconds(std::int64_t t_us) {
  const bool negative = t_us < 0;
  // Work on the magnitude as unsigned so that INT64_MIN is handled too.
  const std::uint64_t magnitude =
      negative ? static_cast<std::uint64_t>(-(t_us + 1)) + 1U : static_cast<std::uint64_t>(t_us);
  return fmt::format("{}{}.{:06}", negative ? "-" : "", magnitude / 1'000'000U, magnitude % 1'000'000U);
}

std::optional<std::int64_t> parse_seconds_to_ns(std::string_view text) {
  std::size_t i = 0;
  bool negative = false;
  if (i < text.size() && (text[i] == '-' || text[i] == '+')) {
    negative = text[i] == '-';
    ++i;
  }
  std::int64_t whole = 0;
  std::size_t whole_digits = 0;
  while (i < text.size() && text[i] >= '0' && text[i] <= '9') {
    if (whole > (std::numeric_limits<std::int64_t>::max() / 10) / 1'000'000'000) return std::nullopt;
    whole = whole * 10 + (text[i] - '0');
    ++i;
    ++whole_digits;
  }
  std::int64_t frac = 0;
  std::size_t frac_digits = 0;
  bool round_up = false;
  if (i < text.size() && text[i] == '.') {
    ++i;
    while (i < text.size() && text[i] >= '0' && text[i] <= '9') {
      if (frac_digits < 9) {
        frac = frac * 10 + (text[i] - '0');
      } else if (frac_digits == 9) {
        round_up = text[i] >= '5';
      }
      ++frac_digits;
      ++i;
    }
  }
  if (whole_digits == 0 && frac_digits == 0) return std::nullopt;
  // Scientific notation (e.g. "1.5e9") is accepted through double as a fallback: rare in TUM files.
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    std::string copy(text);
    char* end = nullptr;
    const double v = std::strtod(copy.c_str(), &end);
    if (end != copy.c_str() + copy.size() || !std::isfinite(v)) return std::nullopt;
    return std::llround(v * 1e9);
  }
  if (i != text.size()) return std::nullopt;
  for (std::size_t d = frac_digits; d < 9; ++d) frac *= 10;
  std::int64_t ns = whole * 1'000'000'000 + frac + (round_up ? 1 : 0);
  return negative ? -ns : ns;
}

}  // namespace esvo
