#include "esvo/common/logging.hpp"

#include <spdlog/spdlog.h>

namespace esvo {

spdlog::logger& logger() {
  // Until the CLI registers a configured "esvo" logger, messages go nowhere: a logger without sinks
  // (the library never creates sinks; tests stay quiet).
  if (auto existing = spdlog::get("esvo")) return *existing;
  static auto fallback = std::make_shared<spdlog::logger>("esvo", spdlog::sinks_init_list{});
  return *fallback;
}

}  // namespace esvo
