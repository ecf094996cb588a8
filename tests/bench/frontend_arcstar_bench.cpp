// Arc* throughput (ns/event, detector loop only, events preloaded) on the real ECD snippets and on
// uniform random events, and the whole frontend (process + make_frame) on a synthetic stereo stream.
// Run: ./build/tests/frontend_arcstar_bench  (counters: ns_per_event, corners_per_event)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <string>

#include "esvo/common/rng.hpp"
#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/stereo_frontend.hpp"
#include "esvo/io/text_events.hpp"
#include "support/test_data.hpp"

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
  const auto path = esvo::test::data_path(std::string("ecd/") + sequence + "/events.txt");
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
BENCHMARK_CAPTURE(BM_ArcStarEcd, shapes_rotation, "shapes_rotation")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_ArcStarEcd, poster_6dof, "poster_6dof")->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_ArcStarUniform(benchmark::State& state) {
  const SensorSize sensor{static_cast<int>(state.range(1)), static_cast<int>(state.range(2))};
  esvo::Rng rng(42);
  EventChunk ev;
  const std::size_t n = 1'000'000;
  for (std::size_t i = 0; i < n; ++i) {
    // 1 M events/s
    ev.push_back({static_cast<std::int64_t>(i),
                  static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(sensor.width_px))),
                  static_cast<std::uint16_t>(rng.uniform_index(static_cast<std::uint32_t>(sensor.height_px))),
                  static_cast<std::int8_t>(rng.uniform_index(2) ? 1 : -1)});
  }
  run_arcstar(state, ev, sensor, 50'000);
}
BENCHMARK(BM_ArcStarUniform)
    ->Args({0, 346, 260})
    ->Args({1, 346, 260})
    ->Args({0, 640, 480})
    ->Args({1, 640, 480})
    ->Unit(benchmark::kMillisecond);

// --- the whole frontend on a synthetic stereo stream ------------------------------------------------
// A pattern of 5 px blocks fired at random times moves by (3, 2) px per frame; the right camera sees it
// at a disparity of 8 px. Each frame = one event per pixel and camera. ns/event over both cameras.
struct SyntheticStereo {
  int w, h;
  std::vector<EventChunk> left, right;
  esvo::StereoRig rig;
};

SyntheticStereo make_stream(int w, int h, int frames) {
  SyntheticStereo s{w, h, {}, {}, {}};
  const esvo::PinholeIntrinsics K{0.6 * w, 0.6 * w, w / 2.0, h / 2.0};
  const esvo::CameraModel cam({w, h}, K, esvo::DistortionModel::None, {});
  s.rig = esvo::make_rectified_rig(cam, cam, esvo::SE3(esvo::SO3(), esvo::Vec3(-0.1, 0.0, 0.0)), K, {w, h});
  esvo::Rng rng(5);
  const int n = 256;
  std::vector<std::int64_t> blocks(static_cast<std::size_t>(n * n));
  for (auto& v : blocks) v = static_cast<std::int64_t>(rng.uniform_index(40'000));
  auto at = [&](int x, int y) {
    const int i = (x + 100) / 5 % n, j = (y + 100) / 5 % n;
    return blocks[static_cast<std::size_t>(j * n + i)] + (x * 7 + y * 13) % 23;
  };
  for (int k = 0; k < frames; ++k) {
    for (int cam_i = 0; cam_i < 2; ++cam_i) {
      struct E {
        std::int64_t t;
        int x, y;
      };
      std::vector<E> ev;
      for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) ev.push_back({k * 100'000 + at(x - 3 * k + (cam_i ? 8 : 0), y - 2 * k), x, y});
      }
      std::stable_sort(ev.begin(), ev.end(), [](const E& a, const E& b) { return a.t < b.t; });
      EventChunk c;
      for (const E& e : ev) c.push_back({e.t, static_cast<std::uint16_t>(e.x), static_cast<std::uint16_t>(e.y), 1});
      (cam_i ? s.right : s.left).push_back(std::move(c));
    }
  }
  return s;
}

void BM_FrontendSynthetic(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const SyntheticStereo s = make_stream(w, h, 4);
  const auto lut = [&](bool left) {
    return esvo::RectificationLut(left ? s.rig.left : s.rig.right, left ? s.rig.R_rect_left : s.rig.R_rect_right,
                                  s.rig.K_rect, s.rig.rect_size);
  };
  const esvo::RectificationLut ll = lut(true), rl = lut(false);
  std::size_t events = 0, quads = 0;
  double process_s = 0.0, frame_s = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    esvo::frontend::StereoFrontend fe(s.rig, ll, rl, esvo::frontend::FrontendConfig{});
    state.ResumeTiming();
    for (std::size_t k = 0; k < s.left.size(); ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      fe.process(esvo::CameraId::Left, s.left[k], 0, s.left[k].size());
      fe.process(esvo::CameraId::Right, s.right[k], 0, s.right[k].size());
      const auto t1 = std::chrono::steady_clock::now();
      quads += fe.make_frame(static_cast<std::int64_t>(k) * 100'000 + 40'100, nullptr).quads.size();
      const auto t2 = std::chrono::steady_clock::now();
      process_s += std::chrono::duration<double>(t1 - t0).count();
      frame_s += std::chrono::duration<double>(t2 - t1).count();
      events += s.left[k].size() + s.right[k].size();
    }
  }
  state.counters["ns_per_event"] =
      benchmark::Counter(static_cast<double>(events), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["process_ns_per_event"] = 1e9 * process_s / static_cast<double>(events);
  state.counters["make_frame_ns_per_event"] = 1e9 * frame_s / static_cast<double>(events);
  state.counters["quads_per_frame"] =
      static_cast<double>(quads) / static_cast<double>(state.iterations() * s.left.size());
}
BENCHMARK(BM_FrontendSynthetic)->Args({346, 260})->Args({640, 480})->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
