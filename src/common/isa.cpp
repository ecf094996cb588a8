#include "esvo/common/isa.hpp"

#include <atomic>
#include <cstdlib>

#include "esvo/common/logging.hpp"

namespace esvo {
namespace {

std::atomic<int> g_cap{static_cast<int>(Isa::Avx512)};

Isa env_capped_isa() noexcept {
  Isa isa = detected_isa();
  if (const char* env = std::getenv("ESVO_ISA"); env != nullptr && *env != '\0') {
    if (const std::optional<Isa> cap = parse_isa(env)) {
      if (*cap < isa) isa = *cap;
    } else {
      logger().warn("ESVO_ISA={} is not one of scalar, avx2, avx512: ignored", env);
    }
  }
  return isa;
}

}  // namespace

Isa detected_isa() noexcept {
  static const Isa detected = [] {
#if defined(__GNUC__) && defined(__x86_64__)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("x86-64-v4") != 0) return Isa::Avx512;
    if (__builtin_cpu_supports("x86-64-v3") != 0) return Isa::Avx2;
#endif
    return Isa::Scalar;
  }();
  return detected;
}

Isa active_isa() noexcept {
  static const Isa capped = env_capped_isa();
  const auto cap = static_cast<Isa>(g_cap.load(std::memory_order_relaxed));
  return cap < capped ? cap : capped;
}

bool isa_supported(Isa isa) noexcept { return isa <= detected_isa(); }

Isa cap_isa(Isa cap) noexcept { return static_cast<Isa>(g_cap.exchange(static_cast<int>(cap))); }

std::string_view isa_name(Isa isa) noexcept {
  switch (isa) {
    case Isa::Avx512:
      return "avx512";
    case Isa::Avx2:
      return "avx2";
    case Isa::Scalar:
      break;
  }
  return "scalar";
}

std::optional<Isa> parse_isa(std::string_view name) noexcept {
  for (const Isa isa : kAllIsas) {
    if (name == isa_name(isa)) return isa;
  }
  return std::nullopt;
}

}  // namespace esvo
