#pragma once
// Simulated sequences for tests and CI thresholds, generated on first use and cached in
// ESVO_TEST_DATA_DIR/<preset>_<format>_<duration>_<seed>/ (deterministic: the same arguments always
// give the same files). Generation goes to a temporary sibling directory that is renamed into place,
// so two test processes racing for the same sequence are safe (the loser discards its copy).

#include <cstdint>
#include <filesystem>
#include <string>

namespace esvo::test {

// `format`: "mvsec" or "dsec". Returns the sequence directory. Throws esvo::Error on failure.
[[nodiscard]] std::filesystem::path ensure_sim_sequence(const std::string& preset, double duration_s,
                                                        std::uint64_t seed, const std::string& format);

}  // namespace esvo::test
