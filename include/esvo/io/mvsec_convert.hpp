#pragma once
// Conversion of MVSEC event rows (float64 [x, y, t_s, p], row-major, 4 values a row) into the
// EventChunk columns, as hdf5_events.hpp states: x, y must be integer-valued pixels inside the sensor,
// |t_s| < kMvsecMaxAbsSeconds, p not NaN; t_us = llround(t_s * 1e6) (halves away from zero), polarity
// p > 0 ? +1 : -1. The AVX-512 path performs the same IEEE operations in the same order as the scalar
// one (bit-identical, tested).

#include <cstddef>
#include <cstdint>

#include "esvo/common/types.hpp"

namespace esvo::io {

inline constexpr double kMvsecMaxAbsSeconds = 9.0e12;  // |t| * 1e6 must fit int64

namespace detail {

// Converts rows [0, n) into t_us/x/y/polarity[0, n) up to the first row that fails a check and returns
// its index (n if none); rows from that one on are not written. `vector` = use the AVX-512 path if the
// CPU has it (same result).
[[nodiscard]] std::size_t convert_mvsec_rows(const double* rows, std::size_t n, SensorSize sensor, std::int64_t* t_us,
                                             std::uint16_t* x, std::uint16_t* y, std::int8_t* polarity,
                                             bool vector = true) noexcept;
// Whether the vector path can run on this CPU (AVX-512F/DQ/VL/BW).
[[nodiscard]] bool mvsec_convert_vector_available() noexcept;

}  // namespace detail
}  // namespace esvo::io
