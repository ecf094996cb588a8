#pragma once
// The project's only source of randomness: a fully specified generator whose output is identical on
// every compiler and platform (the standard library's distributions are implementation-defined).
// Engine: SplitMix64 (Steele, Lea, Flood 2014). Substreams are derived by hashing (seed, stream name,
// index), so that e.g. the RANSAC draws of estimate k do not depend on how many numbers estimate k-1
// used, and a change in one module never reshuffles another:
//
//   Rng rng = Rng::derive(config.random_seed, "ransac", estimate_index);
//   std::uint32_t i = rng.uniform_index(n);
//
// Never use rand(), std::random_device, time seeds or std::*_distribution in this project.

#include <cstdint>
#include <string_view>

namespace esvo {

// FNV-1a 64-bit hash of bytes: stable across platforms and runs, unlike std::hash (stream names,
// config identifiers).
[[nodiscard]] constexpr std::uint64_t fnv1a64(std::string_view bytes) noexcept {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : bytes) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept : state_(seed) {}

  // Independent substream `index` of the named `stream` of `seed`.
  [[nodiscard]] static Rng derive(std::uint64_t seed, std::string_view stream, std::uint64_t index = 0) noexcept;

  std::uint64_t next_u64() noexcept;
  // Uniform in [0, 1) with 53 random bits.
  double uniform01() noexcept;
  // Uniform in [lo, hi).
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform01(); }
  // Unbiased uniform integer in [0, n); n must be > 0 (returns 0 for n == 0).
  std::uint32_t uniform_index(std::uint32_t n) noexcept;
  // Standard normal deviate (Marsaglia polar method, own implementation).
  double normal() noexcept;

  bool operator==(const Rng&) const = default;

 private:
  std::uint64_t state_;
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace esvo
