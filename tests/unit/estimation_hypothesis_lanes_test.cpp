// Estimation: the RANSAC hypotheses solved in vector lanes are bit-identical to their plain C++ twin
// (solve_pose3_scalar: status, pose, cost, iterations) at every level, over converging, stalling,
// iteration-capped and failing samples; the twin agrees with solve_pose to rounding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/hypothesis_lanes.hpp"
#include "esvo/estimation/small_solve.hpp"
#include "support/lanes_isa.hpp"
#include "support/stereo_pose_problem.hpp"

namespace esvo::estimation {
namespace {

class HypothesisLanes : public test::IsaTest {};

bool same_bits(const SolverResult& a, const SolverResult& b) {
  const auto& qa = a.T_cur_prev.so3().quaternion().coeffs();
  const auto& qb = b.T_cur_prev.so3().quaternion().coeffs();
  return a.status == b.status && a.iterations == b.iterations && std::memcmp(&a.cost, &b.cost, sizeof a.cost) == 0 &&
         std::memcmp(qa.data(), qb.data(), 4 * sizeof(double)) == 0 &&
         std::memcmp(a.T_cur_prev.translation().data(), b.T_cur_prev.translation().data(), 3 * sizeof(double)) == 0;
}

using Sample = std::array<const StereoPoint*, 3>;

// The twin against solve_pose (the solver it stands for): the same outcome, the same cost to rounding.
void expect_like_solve_pose(const Sample& sample, const SolverResult& twin, const RectifiedStereoCamera& camera,
                            const SE3& prior, int max_iterations, double step) {
  const std::array<StereoPoint, 3> pts{*sample[0], *sample[1], *sample[2]};
  const SolverResult expected = solve_pose(pts, camera, prior, max_iterations, step, 0);
  ASSERT_EQ(twin.status, expected.status);
  if (std::isfinite(expected.cost)) {
    ASSERT_NEAR(twin.cost, expected.cost, 1e-9 * (1.0 + expected.cost));
  }
}

// Every batch size 1..11 of consecutive samples through the kernel at the test's level, against the
// twin sample by sample, bit for bit.
void expect_lanes_match_one(const std::vector<Sample>& samples, const RectifiedStereoCamera& camera, const SE3& prior,
                            int max_iterations, double step, std::map<SolverStatus, int>* statuses) {
  std::vector<SolverResult> twin(samples.size());
  solve_pose3_scalar(samples, camera, prior, max_iterations, step, twin.data());
  for (std::size_t k = 0; k < samples.size(); ++k) {
    expect_like_solve_pose(samples[k], twin[k], camera, prior, max_iterations, step);
    ++(*statuses)[twin[k].status];
  }
  std::size_t begin = 0;
  std::size_t width = 1;
  while (begin < samples.size()) {
    const std::size_t count = std::min(width, samples.size() - begin);
    const std::span<const Sample> batch(samples.data() + begin, count);
    SolverResult lanes[kHypothesisLanes + 3];
    solve_pose3_lanes(batch, camera, prior, max_iterations, step, lanes);
    for (std::size_t k = 0; k < count; ++k) {
      ASSERT_TRUE(same_bits(lanes[k], twin[begin + k]))
          << "sample " << begin + k << " status " << int(twin[begin + k].status) << " vs " << int(lanes[k].status);
    }
    begin += count;
    width = width % (kHypothesisLanes + 3) + 1;  // 1 .. 11: fewer and more samples than lanes
  }
  // All samples through the lanes at once.
  std::vector<SolverResult> all(samples.size());
  solve_pose3_lanes(samples, camera, prior, max_iterations, step, all.data());
  for (std::size_t k = 0; k < samples.size(); ++k) ASSERT_TRUE(same_bits(all[k], twin[k])) << "sample " << k;
}

void expect_lanes_match(const std::vector<Sample>& samples, const RectifiedStereoCamera& camera, const SE3& prior,
                        int max_iterations, double step, std::map<SolverStatus, int>* statuses) {
  expect_lanes_match_one(samples, camera, prior, max_iterations, step, statuses);
}

std::vector<Sample> random_samples(Rng& rng, const std::vector<StereoPoint>& pts, int count) {
  std::vector<Sample> out;
  const auto n = static_cast<std::uint32_t>(pts.size());
  for (int k = 0; k < count; ++k) {
    out.push_back({&pts[rng.uniform_index(n)], &pts[rng.uniform_index(n)], &pts[rng.uniform_index(n)]});
  }
  return out;
}

TEST_P(HypothesisLanes, MatchSolvePoseOnPoseProblems) {
  std::map<SolverStatus, int> statuses;
  for (int problem = 0; problem < 4; ++problem) {
    test::PoseProblemOptions o = problem % 2 == 0 ? test::mvsec_like(60, 0.4) : test::dsec_like(60, 0.4);
    o.seed = static_cast<std::uint64_t>(problem + 1);
    const test::PoseProblem p = test::make_pose_problem(o);
    std::vector<StereoPoint> pts;
    triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
    Rng rng(static_cast<std::uint64_t>(100 + problem));
    const std::vector<Sample> samples = random_samples(rng, pts, 300);  // duplicates included: singular
    // Priors: identity, near the truth, and a poor one; default and tight iteration caps.
    const SE3 priors[3] = {SE3(), SE3::exp((Vec6() << 0.001, 0.0, -0.002, 0.0, 0.001, 0.0).finished()) * p.T_cur_prev,
                           SE3::exp((Vec6() << 0.3, -0.2, 0.5, 0.2, -0.1, 0.3).finished())};
    for (const SE3& prior : priors) {
      expect_lanes_match(samples, p.camera, prior, 10, 1e-6, &statuses);
      expect_lanes_match(samples, p.camera, prior, 3, 1e-6, &statuses);
      expect_lanes_match(samples, p.camera, prior, 20, 1e-10, &statuses);
      expect_lanes_match(samples, p.camera, prior, 1, 1e-6, &statuses);
    }
  }
  EXPECT_GT(statuses[SolverStatus::Converged], 100);
  EXPECT_GT(statuses[SolverStatus::MaxIterations], 100);
  EXPECT_GT(statuses[SolverStatus::Stalled], 100);
  EXPECT_GT(statuses[SolverStatus::Failed], 100);
}

TEST_P(HypothesisLanes, PointsBehindTheCameraAndNonFinitePriors) {
  const test::PoseProblem p = test::make_pose_problem(test::mvsec_like(20, 0.0));
  std::vector<StereoPoint> pts;
  triangulate_quads(p.quads, p.camera, TriangulationConfig{}, &pts);
  std::map<SolverStatus, int> statuses;
  Rng rng(5);
  const std::vector<Sample> samples = random_samples(rng, pts, 40);
  // Pushes the points to z <= 0 in the current frame: the initial cost is infinite.
  const SE3 behind(SO3(), Vec3(0.0, 0.0, -10.0));
  expect_lanes_match(samples, p.camera, behind, 10, 1e-6, &statuses);
  EXPECT_EQ(statuses[SolverStatus::Failed], 40);  // 40 samples
  SE3 nan_prior;
  nan_prior.translation().x() = std::numeric_limits<double>::quiet_NaN();
  statuses.clear();
  expect_lanes_match(samples, p.camera, nan_prior, 10, 1e-6, &statuses);
  EXPECT_EQ(statuses[SolverStatus::Failed], 40);  // 40 samples
}

ESVO_INSTANTIATE_ISA_TESTS(HypothesisLanes);

}  // namespace
}  // namespace esvo::estimation
