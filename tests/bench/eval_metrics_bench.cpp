// Benchmark: the whole evaluation (association, alignment, ATE, 5 relative lengths, RPE 1 s, path
// lengths) of 100 000 matched poses. Acceptance: < 2 s on one core.
#include <benchmark/benchmark.h>

#include <cmath>

#include "esvo/common/rng.hpp"
#include "esvo/eval/evaluate.hpp"

namespace {

esvo::io::Trajectory make(std::size_t n, std::int64_t offset_ns, double noise, std::uint64_t seed) {
  esvo::io::Trajectory tr;
  esvo::Rng rng = esvo::Rng::derive(seed, "eval_bench");
  for (std::size_t i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * 0.01;
    const esvo::Vec3 p(10.0 * std::sin(0.05 * t), 6.0 * std::sin(0.1 * t), 0.5 * std::cos(0.03 * t));
    const esvo::SO3 R = esvo::SO3::exp(esvo::Vec3(0.1 * std::sin(0.5 * t), 0.2 * std::cos(0.3 * t), 0.02 * t));
    tr.t_ns.push_back(1'500'000'000'000'000'000LL + static_cast<std::int64_t>(i) * 10'000'000 + offset_ns);
    tr.poses.emplace_back(R, p + noise * esvo::Vec3(rng.normal(), rng.normal(), rng.normal()));
  }
  return tr;
}

void BM_Evaluate100k(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const esvo::io::Trajectory ref = make(n, 0, 0.0, 1);
  const esvo::io::Trajectory est = make(n, 2'000'000, 0.01, 2);
  esvo::eval::EvalOptions o;
  for (auto _ : state) {
    const auto r = esvo::eval::evaluate(est, ref, o);
    benchmark::DoNotOptimize(r.paper.t_pct);
    state.counters["matched"] = static_cast<double>(r.evaluated.size());
  }
}
BENCHMARK(BM_Evaluate100k)->Arg(2000)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
