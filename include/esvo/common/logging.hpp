#pragma once
// The library's one named logger ("esvo"). The library only logs through it and never configures
// sinks or levels: the CLI does (--log-level, --quiet). No logging per event; logging never changes
// control flow.

#include <spdlog/logger.h>

namespace esvo {

[[nodiscard]] spdlog::logger& logger();

}  // namespace esvo
