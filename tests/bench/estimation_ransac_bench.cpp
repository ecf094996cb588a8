// µs per estimate_motion call (triangulation + RANSAC + refinement), default config (200 hypotheses;
// the *Adaptive variant with ransac.confidence = 0.999),
// on synthetic MVSEC-like and DSEC-like problems with 100 / 300 quads and 0 / 30 / 60 % outliers.
#include <benchmark/benchmark.h>

#include "esvo/estimation/motion_estimator.hpp"
#include "esvo/estimation/pose_solver.hpp"
#include "support/stereo_pose_problem.hpp"

namespace {

using namespace esvo;
using namespace esvo::estimation;

void run(benchmark::State& state, bool dsec, double confidence = 0.0) {
  const int n = static_cast<int>(state.range(0));
  const double outliers = static_cast<double>(state.range(1)) / 100.0;
  const test::PoseProblem p =
      test::make_pose_problem(dsec ? test::dsec_like(n, outliers) : test::mvsec_like(n, outliers));
  EstimationConfig config;
  config.ransac.confidence = confidence;
  std::uint64_t hypotheses = 0;
  std::uint64_t k = 0;
  std::uint64_t ok = 0;
  for (auto _ : state) {
    Rng rng = Rng::derive(0, "ransac", k++);
    const MotionEstimate est = estimate_motion(p.quads, p.camera, config, rng, SE3());
    ok += est.ok() ? 1 : 0;
    hypotheses += est.ransac.hypotheses;
    benchmark::DoNotOptimize(est.T_cur_prev);
  }
  state.counters["ok_ratio"] = static_cast<double>(ok) / static_cast<double>(std::max<std::uint64_t>(1, k));
  state.counters["hypotheses"] = static_cast<double>(hypotheses) / static_cast<double>(std::max<std::uint64_t>(1, k));
}

void BM_EstimateMotionMvsec(benchmark::State& state) { run(state, false); }
void BM_EstimateMotionDsec(benchmark::State& state) { run(state, true); }
// ransac.confidence = 0.999: adaptive stop.
void BM_EstimateMotionMvsecAdaptive(benchmark::State& state) { run(state, false, 0.999); }

// One 3-point hypothesis (the RANSAC inner loop's solver).
void BM_Hypothesis3Point(benchmark::State& state) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(3, 0.0));
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
  const RansacConfig rc;
  for (auto _ : state) {
    const SolverResult r =
        solve_pose(pts, p.camera, SE3(), rc.hypothesis_max_iterations, rc.hypothesis_convergence_step);
    benchmark::DoNotOptimize(r.T_cur_prev);
  }
}

}  // namespace

BENCHMARK(BM_EstimateMotionMvsec)->ArgsProduct({{100, 300}, {0, 30, 60}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EstimateMotionDsec)->ArgsProduct({{100, 300}, {0, 30, 60}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_EstimateMotionMvsecAdaptive)->ArgsProduct({{100, 300}, {0, 30, 60}})->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Hypothesis3Point)->Unit(benchmark::kNanosecond);

BENCHMARK_MAIN();
