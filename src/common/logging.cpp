#include "esvo/common/logging.hpp"

#include <spdlog/sinks/null_sink.h>
#include <spdlog/spdlog.h>

namespace esvo {

spdlog::logger& logger() {
  // Until the CLI registers a configured "esvo" logger, messages go nowhere (tests stay quiet).
  if (auto existing = spdlog::get("esvo")) return *existing;
  static auto fallback = std::make_shared<spdlog::logger>("esvo", std::make_shared<spdlog::sinks::null_sink_mt>());
  return *fallback;
}

}  // namespace esvo
