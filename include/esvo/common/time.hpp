#pragma once
// int64 microsecond time helpers. Output formatting goes through integers, never through double, so
// that the same timestamp always prints the same bytes.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace esvo {

inline constexpr std::int64_t kUsPerSecond = 1'000'000;
inline constexpr std::int64_t kUsPerMs = 1'000;

// Seconds as double -> µs, rounded to nearest (MVSEC float64 Unix-time seconds). Throws DataError for
// NaN/inf or values outside the int64 µs range.
[[nodiscard]] std::int64_t seconds_to_us(double t_s);

// "S.ffffff": seconds with exactly 6 decimals, formatted from the integer (negative values handled).
[[nodiscard]] std::string format_us_as_seconds(std::int64_t t_us);

// Parses a decimal seconds string ("1504645177.500123", "-0.5", "12") exactly into integer
// nanoseconds (digits past the 9th decimal are rounded half away from zero). nullopt if not a number.
[[nodiscard]] std::optional<std::int64_t> parse_seconds_to_ns(std::string_view text);

}  // namespace esvo
