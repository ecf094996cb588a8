// Arc* throughput (ns/event, detector loop only, events preloaded) on the real ECD snippets and on
// uniform random events, and the whole frontend (process + make_frame) on a synthetic stereo stream.
// Run: ./build/tests/frontend_arcstar_bench  (counters: ns_per_event, corners_per_event)
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "esvo/io/text_events.hpp"

namespace {

using esvo::EventChunk;
using esvo::SensorSize;

// batch = true: ArcStarDetector::process_range (prefetching); false: process() per event.
void run_arcstar(benchmark::State& state, const EventChunk& ev, SensorSize sensor, std::int64_t kappa) {
  const bool batch = state.range(0) != 0;
  std::size_t corners = 0;
  std::size_t events = 0;
  esvo::frontend::ArcStarDetector d(sensor, kappa);
  for (auto _ : state) {
    state.PauseTiming();
    d.reset();
    state.ResumeTiming();
    if (batch) {
      d.process_range(ev, 0, ev.size(), [&](std::size_t) { ++corners; });
    } else {
      for (std::size_t i = 0; i < ev.size(); ++i) {
        corners += d.process(ev.t_us[i], ev.x[i], ev.y[i], ev.polarity[i] > 0) ? 1 : 0;
      }
    }
    events += ev.size();
    benchmark::DoNotOptimize(corners);
  }
  state.counters["ns_per_event"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["corners_per_event"] = static_cast<double>(corners) / static_cast<double>(events);
}

void BM_ArcStarEcd(benchmark::State& state, const char* sequence) {
  const auto path = std::filesystem::path(ESVO_SHARED_DIR) / "realdata" / sequence / "events.txt";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError("ECD snippet missing");
    return;
  }
  const auto text = esvo::io::read_text_events(path, SensorSize{240, 180});
  // Exact ns as the `corners` command uses; repeat the snippet shifted in time for a longer run.
  EventChunk ev;
  const std::int64_t span = text.t_ns.back() - text.t_ns.front() + 1'000'000'000;
  for (int rep = 0; rep < 10; ++rep) {
    for (std::size_t i = 0; i < text.size(); ++i) {
      ev.push_back({text.t_ns[i] + rep * span, text.x[i], text.y[i], text.polarity[i]});
    }
  }
  run_arcstar(state, ev, {240, 180}, 50'000'000);
}
BENCHMARK_CAPTURE(BM_ArcStarEcd, shapes_rotation, "ecd_shapes_rotation")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ArcStarEcd, poster_6dof, "ecd_poster_6dof")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ArcStarUniform(benchmark::State& state) {
  const SensorSize sensor{static_cast<int>(state.range(1)), static_cast<int>(state.range(2))};
  esvo::Rng rng(42);
  EventChunk ev;
  const std::size_t n = 1'000'000;
  for (std::size_t i = 0; i < n; ++i) {
    // 1 M events/s
    ev.push_back({static_cast<std::int64_t>(i), static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(sensor.width_px))),
                  static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(sensor.height_px))),
                  static_cast<std::int8_t>(rng.uniform_index(2) ? 1 : -1)});
  }
  run_arcstar(state, ev, sensor, 50'000);
}
BENCHMARK(BM_ArcStarUniform)->Args({0, 346, 260})->Args({1, 346, 260})->Args({0, 640, 480})->Args({1, 640, 480})
    ->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
