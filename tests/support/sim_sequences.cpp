#include "support/sim_sequences.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <system_error>

#include "esvo/common/error.hpp"
#include "esvo/sim/generate.hpp"
#include "esvo/sim/presets.hpp"

#ifndef ESVO_TEST_DATA_DIR  // benchmarks do not define it
#define ESVO_TEST_DATA_DIR "esvo_testdata"
#endif

namespace esvo::test {
namespace fs = std::filesystem;

fs::path ensure_sim_sequence(const std::string& preset, double duration_s, std::uint64_t seed,
                             const std::string& format) {
  const fs::path root(ESVO_TEST_DATA_DIR);
  const fs::path dir = root / fmt::format("{}_{}_{}_{}", preset, format, duration_s, seed);
  std::error_code ec;
  if (fs::exists(dir / "sim.json", ec)) return dir;
  fs::create_directories(root, ec);
  static std::atomic<int> counter{0};
  const fs::path temp =
      root / fmt::format(".{}.tmp.{}.{}", dir.filename().string(), static_cast<long>(::getpid()), counter.fetch_add(1));
  fs::remove_all(temp, ec);
  fs::create_directories(temp, ec);
  if (ec) throw IoError(fmt::format("{}: cannot create ({})", temp.string(), ec.message()));
  try {
    sim::GenerateRequest req;
    req.preset = preset;
    req.options = sim::preset_options(preset, duration_s, seed);
    req.seed = seed;
    req.format = sim::parse_format(format);
    req.name = preset;
    req.output_dir = temp;
    (void)sim::generate_sequence(req, nullptr);
  } catch (...) {
    fs::remove_all(temp, ec);
    throw;
  }
  // sim.json is written last, so a directory with sim.json is complete.
  fs::rename(temp, dir, ec);
  if (ec) {
    // Another process won the race (the target exists and is not empty): use its copy.
    std::error_code ec2;
    fs::remove_all(temp, ec2);
    if (!fs::exists(dir / "sim.json", ec2)) {
      throw IoError(fmt::format("{}: cannot move the generated sequence into place ({})", dir.string(), ec.message()));
    }
  }
  return dir;
}

}  // namespace esvo::test
