#include "esvo/sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <future>
#include <thread>

#include "esvo/common/error.hpp"

namespace esvo::sim {

Simulator::Simulator(const SimOptions& options, std::uint64_t seed)
    : options_(options), seed_(seed), duration_us_(std::llround(options.duration_s * 1e6)) {
  std::vector<ConfigIssue> issues;
  if (options.events.min_step_us > options.events.max_step_us) {
    issues.push_back({"/events/min_step_us", "must not exceed /events/max_step_us"});
  }
  if (options.trajectory.kind == TrajectoryKind::Car && options.scene.kind != SceneKind::Street) {
    issues.push_back({"/trajectory/kind", "= \"car\": needs the street scene"});
  }
  if (duration_us_ <= 0) issues.push_back({"/duration_s", "must be positive"});
  if (!issues.empty()) throw ConfigError("sim options", issues);
  scene_ = std::make_unique<Scene>(options.scene, seed);
  trajectory_ = std::make_unique<Trajectory>(options.trajectory, duration_us_, *scene_, seed);
  rig_ = make_rig(options.rig);
}

SE3 Simulator::right_pose(std::int64_t t_us) const { return trajectory_->pose(t_us) * rig_.rig.T_right_left.inverse(); }

SimStats Simulator::run(EventSink& sink, ProgressSink* progress) {
  const EventModelOptions& eo = options_.events;
  EventCamera left(rig_.rig.left, eo, seed_, 0);
  EventModelOptions right_eo = eo;
  right_eo.threshold_pos *= eo.right_threshold_scale;
  right_eo.threshold_neg *= eo.right_threshold_scale;
  right_eo.threshold_sigma *= eo.right_threshold_scale;
  EventCamera right(rig_.rig.right, right_eo, seed_, 1);
  const Mat6 Ad_rl = rig_.rig.T_right_left.adjoint();
  auto twist_right = [&](const Vec6& xi_left) -> Vec6 { return Ad_rl * xi_left; };

  SimStats stats;
  stats.duration_us = duration_us_;
  std::int64_t t = 0;
  {
    const Vec6 xi = trajectory_->twist(t);
    left.reset(*scene_, trajectory_->pose(t), xi, t);
    right.reset(*scene_, right_pose(t), twist_right(xi), t);
  }
  EventChunk out_left, out_right;
  const bool concurrent = std::thread::hardware_concurrency() > 1;
  double prev_dt = static_cast<double>(eo.min_step_us);
  std::uint64_t step = 0;
  while (t < duration_us_) {
    const double rate = std::max(left.max_motion_px_per_s(), right.max_motion_px_per_s()) * 1.25;
    double dt = rate > 1e-9 ? eo.max_motion_px / rate * 1e6 : static_cast<double>(eo.max_step_us);
    dt = std::min(dt, 1.5 * prev_dt);
    dt = std::clamp(dt, static_cast<double>(eo.min_step_us), static_cast<double>(eo.max_step_us));
    const std::int64_t t1 = std::min(duration_us_, t + std::max<std::int64_t>(1, std::llround(dt)));
    prev_dt = static_cast<double>(t1 - t);
    stats.max_step_us = std::max(stats.max_step_us, t1 - t);
    out_left.clear();
    out_right.clear();
    const Vec6 xi = trajectory_->twist(t1);
    const bool last = t1 >= duration_us_;
    // The right camera renders on a second core while the left one renders here. The cameras share
    // only the const scene and trajectory and each draws from its own seeded stream, so their events
    // do not depend on the threads' timing.
    auto render_right = [&, t0 = t] {
      right.step(*scene_, right_pose(t1), twist_right(xi), t1, t1 - t0, last, step, &out_right);
    };
    std::future<void> right_done;
    if (concurrent) right_done = std::async(std::launch::async, render_right);
    left.step(*scene_, trajectory_->pose(t1), xi, t1, t1 - t, last, step, &out_left);
    if (concurrent) {
      right_done.get();  // rethrows what the right camera threw
    } else {
      render_right();
    }
    sink.write(out_left, out_right);
    stats.events_left += out_left.size();
    stats.events_right += out_right.size();
    ++step;
    t = t1;
    if (progress != nullptr && (step % 16 == 0 || t >= duration_us_)) {
      progress->update(static_cast<double>(t) / static_cast<double>(duration_us_),
                       stats.events_left + stats.events_right);
    }
  }
  stats.render_steps = step;
  stats.pixel_renders = left.pixel_renders() + right.pixel_renders();
  return stats;
}

std::vector<std::int64_t> ground_truth_times(const SimOptions& options) {
  const std::int64_t duration_us = std::llround(options.duration_s * 1e6);
  std::vector<std::int64_t> times;
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t t = std::llround(static_cast<double>(k) * 1e6 / options.gt_rate_hz);
    if (t > duration_us) break;
    times.push_back(t);
  }
  return times;
}

double path_length_m(const std::vector<SE3>& poses) {
  double sum = 0.0;
  for (std::size_t i = 1; i < poses.size(); ++i) sum += (poses[i].translation() - poses[i - 1].translation()).norm();
  return sum;
}

}  // namespace esvo::sim
