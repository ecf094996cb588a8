#pragma once
// What `run` reads from the sim.json that `simulate` writes next to a simulated sequence.

#include <filesystem>
#include <vector>

#include "esvo/common/types.hpp"

namespace esvo::app {

// The hover intervals of a simulated sequence in `dir` (sim.json's hover_intervals_us); none when
// there is no sim.json or it has none. A malformed hover_intervals_us is a DataError.
[[nodiscard]] std::vector<TimeWindow> simulated_hover_intervals(const std::filesystem::path& dir);

}  // namespace esvo::app
