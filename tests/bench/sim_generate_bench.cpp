// Generation speed of the simulator (issue 4 budget: 10 s of mvsec_indoor_flying < 60 s, 10 s of
// dsec_driving < 10 min on one core). The full-length runs are long; by default 1 s of each preset is
// timed (simulated seconds per wall second and events/s are reported as counters), and
//   ESVO_BENCH_FULL=1 sim_generate_bench --benchmark_filter=Full
// times the full 10 s sequences written in their layouts (into a temporary directory).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "esvo/sim/generate.hpp"
#include "esvo/sim/presets.hpp"
#include "esvo/sim/simulator.hpp"

namespace {

class CountingSink final : public esvo::sim::EventSink {
 public:
  void write(const esvo::EventChunk& l, const esvo::EventChunk& r) override { n += l.size() + r.size(); }
  std::uint64_t n = 0;
};

void BM_Simulate(benchmark::State& state, const std::string& preset, double duration_s) {
  std::uint64_t events = 0, pixels = 0;
  for (auto _ : state) {
    esvo::sim::Simulator sim(esvo::sim::preset_options(preset, duration_s, 1), 1);
    CountingSink sink;
    const auto stats = sim.run(sink);
    events += sink.n;
    pixels += stats.pixel_renders;
    benchmark::DoNotOptimize(sink.n);
  }
  const double iters = static_cast<double>(state.iterations());
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(duration_s * iters, benchmark::Counter::kIsRate);
  state.counters["events_per_sim_s_per_cam"] = static_cast<double>(events) / iters / duration_s / 2.0;
  state.counters["pixel_renders_per_s"] = benchmark::Counter(static_cast<double>(pixels), benchmark::Counter::kIsRate);
}

void BM_Full(benchmark::State& state, const std::string& preset) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("esvo_sim_bench_" + std::to_string(::getpid()));
  for (auto _ : state) {
    fs::remove_all(dir);
    fs::create_directories(dir);
    esvo::sim::GenerateRequest req;
    req.preset = preset;
    req.options = esvo::sim::preset_options(preset, 10.0, 1);
    req.seed = 1;
    req.format = esvo::sim::preset_format(preset);
    req.name = preset;
    req.output_dir = dir;
    const auto s = esvo::sim::generate_sequence(req);
    state.counters["events_per_s_left"] = static_cast<double>(s.stats.events_left) / 10.0;
    state.counters["events_per_s_right"] = static_cast<double>(s.stats.events_right) / 10.0;
    state.counters["path_length_m"] = s.path_length_m;
  }
  fs::remove_all(dir);
}

BENCHMARK_CAPTURE(BM_Simulate, mvsec_indoor_flying_1s, std::string("mvsec_indoor_flying"), 1.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Simulate, dsec_driving_1s, std::string("dsec_driving"), 1.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Simulate, tiny_mvsec_2s, std::string("tiny_mvsec"), 2.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_Simulate, tiny_dsec_1s, std::string("tiny_dsec"), 1.0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
}  // namespace

int main(int argc, char** argv) {
  // The full 10 s runs take minutes: only with ESVO_BENCH_FULL=1.
  if (const char* full = std::getenv("ESVO_BENCH_FULL"); full != nullptr && std::string(full) == "1") {
    benchmark::RegisterBenchmark("BM_Full/mvsec_indoor_flying_10s", BM_Full, std::string("mvsec_indoor_flying"))
        ->Unit(benchmark::kSecond)
        ->Iterations(1);
    benchmark::RegisterBenchmark("BM_Full/dsec_driving_10s", BM_Full, std::string("dsec_driving"))
        ->Unit(benchmark::kSecond)
        ->Iterations(1);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
