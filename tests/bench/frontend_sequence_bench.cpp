// Arc* on the events of a real or simulated sequence directory (left camera, preloaded): ns/event of
// ArcStarDetector::process_range, and where the events leave the detector (filter, border, small
// circle, large circle), which tells what the per-event cost is made of.
//
//   ESVO_BENCH_SEQUENCE=/path/to/sequence ./build/tests/frontend_sequence_bench
//   [ESVO_BENCH_DATASET=mvsec|dsec (default: discovered)] [ESVO_BENCH_FILTER_US=50000]
// Without ESVO_BENCH_SEQUENCE the benchmark is skipped (reported as an error, not a failure).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/io/event_source.hpp"
#include "esvo/io/input_config.hpp"
#include "esvo/io/sequence.hpp"

namespace {

using esvo::EventChunk;
using esvo::SensorSize;
using namespace esvo::frontend;

struct Loaded {
  EventChunk left;
  SensorSize sensor;
  bool ok = false;
  std::string error;
};

const Loaded& loaded() {
  static const Loaded data = [] {
    Loaded l;
    const char* dir = std::getenv("ESVO_BENCH_SEQUENCE");
    if (dir == nullptr) {
      l.error = "set ESVO_BENCH_SEQUENCE to a sequence directory";
      return l;
    }
    try {
      esvo::io::InputConfig cfg;
      cfg.path = dir;
      if (const char* kind = std::getenv("ESVO_BENCH_DATASET")) {
        cfg.dataset = std::string(kind) == "dsec" ? esvo::io::DatasetKind::Dsec : esvo::io::DatasetKind::Mvsec;
      }
      esvo::io::OpenedSequence seq = esvo::io::open_sequence(cfg);
      l.sensor = seq.source->info().sensor;
      esvo::io::ChunkCursor cursor(*seq.source, 50'000, seq.window);
      esvo::StereoEventChunk chunk;
      while (cursor.next(&chunk)) {
        for (std::size_t i = 0; i < chunk.left.size(); ++i) {
          l.left.push_back({chunk.left.t_us[i], chunk.left.x[i], chunk.left.y[i], chunk.left.polarity[i]});
        }
      }
      l.ok = true;
    } catch (const std::exception& e) {
      l.error = e.what();
    }
    return l;
  }();
  return data;
}

std::int64_t filter_us() {
  const char* f = std::getenv("ESVO_BENCH_FILTER_US");
  return f != nullptr ? std::atoll(f) : ArcStarConfig{}.filter_us;
}

void BM_ArcStarSequence(benchmark::State& state) {
  const Loaded& l = loaded();
  if (!l.ok) {
    state.SkipWithError(l.error.c_str());
    return;
  }
  ArcStarDetector d(l.sensor, filter_us());
  std::size_t corners = 0, events = 0;
  for (auto _ : state) {
    state.PauseTiming();
    d.reset();
    state.ResumeTiming();
    d.process_range(l.left, 0, l.left.size(), [&](std::size_t) { ++corners; });
    events += l.left.size();
    benchmark::DoNotOptimize(corners);
  }
  state.counters["ns_per_event"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["corners_per_event"] = static_cast<double>(corners) / static_cast<double>(events);
}
BENCHMARK(BM_ArcStarSequence)->Unit(benchmark::kMillisecond);

// Where the events leave Arc* (untimed statistics; the same rules, replayed on the public maps).
void BM_ArcStarSequenceStages(benchmark::State& state) {
  const Loaded& l = loaded();
  if (!l.ok) {
    state.SkipWithError(l.error.c_str());
    return;
  }
  std::size_t filtered = 0, border = 0, small_fail = 0, large_fail = 0, corners = 0;
  for (auto _ : state) {
    ArcStarDetector d(l.sensor, filter_us());
    filtered = border = small_fail = large_fail = corners = 0;
    const int w = l.sensor.width_px, h = l.sensor.height_px;
    for (std::size_t i = 0; i < l.left.size(); ++i) {
      const int x = l.left.x[i], y = l.left.y[i];
      const bool pos = l.left.polarity[i] > 0;
      const std::int64_t t = l.left.t_us[i];
      const std::int64_t mine = d.t_last(x, y, pos), other = d.t_last(x, y, !pos);
      const bool corner = d.process(t, x, y, pos);
      corners += corner ? 1 : 0;
      if (!(t > mine + d.filter_ticks() || other > mine)) {
        ++filtered;
        continue;
      }
      if (x < kArcStarBorderPx || x >= w - kArcStarBorderPx || y < kArcStarBorderPx || y >= h - kArcStarBorderPx) {
        ++border;
        continue;
      }
      std::int64_t v[kLargeCircleSize];
      for (int k = 0; k < kSmallCircleSize; ++k) {
        v[k] = d.t_ref(x + kSmallCircle[static_cast<std::size_t>(k)][0],
                       y + kSmallCircle[static_cast<std::size_t>(k)][1], pos);
      }
      if (!arc_passes<kSmallCircleSize, 3, 6>(v)) {
        ++small_fail;
        continue;
      }
      if (!corner) ++large_fail;
    }
  }
  const auto n = static_cast<double>(l.left.size());
  state.counters["events"] = n;
  state.counters["filtered"] = static_cast<double>(filtered) / n;
  state.counters["border"] = static_cast<double>(border) / n;
  state.counters["small_fail"] = static_cast<double>(small_fail) / n;
  state.counters["large_fail"] = static_cast<double>(large_fail) / n;
  state.counters["corners"] = static_cast<double>(corners) / n;
}
BENCHMARK(BM_ArcStarSequenceStages)->Iterations(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
