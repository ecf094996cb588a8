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
// its index (n if none); rows from that one on are not written. Runs the AVX-512 kernel where
// active_isa() allows (the same result), the scalar twin for the rest.
[[nodiscard]] std::size_t convert_mvsec_rows(const double* rows, std::size_t n, SensorSize sensor, std::int64_t* t_us,
                                             std::uint16_t* x, std::uint16_t* y, std::int8_t* polarity) noexcept;

// The plain C++ conversion of rows [begin, n) (what convert_mvsec_rows means), and the AVX-512 kernel,
// which converts whole groups of 8 rows from 0 and returns where it stopped (a group with a bad row,
// or fewer than 8 left); callable only where isa_supported(Isa::Avx512).
[[nodiscard]] std::size_t convert_mvsec_rows_scalar(const double* rows, std::size_t begin, std::size_t n, double w,
                                                    double h, std::int64_t* t_us, std::uint16_t* x, std::uint16_t* y,
                                                    std::int8_t* polarity) noexcept;
[[nodiscard]] std::size_t convert_mvsec_rows_avx512(const double* rows, std::size_t n, double w, double h,
                                                    std::int64_t* t_us, std::uint16_t* x, std::uint16_t* y,
                                                    std::int8_t* polarity) noexcept;

}  // namespace detail
}  // namespace esvo::io
