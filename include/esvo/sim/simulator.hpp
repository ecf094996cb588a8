#pragma once
// The stereo event simulator: scene -> trajectory -> rig -> two event cameras, stepped with an
// adaptive render step so that no pixel moves more than max_motion_px between renders
// (dt = max_motion_px / (1.25 · max(px/s of both cameras)), growth limited to 1.5x per step, clamped
// to [min_step_us, max_step_us]).
//
// Times are µs from the start of the sequence (0 .. duration); the writers add the dataset's clock.
// Events reach the sink step by step, sorted by time per camera, so a whole sequence is never held
// in memory. Everything is deterministic for a given (options, seed).

#include <cstdint>
#include <memory>
#include <vector>

#include "esvo/common/progress.hpp"
#include "esvo/common/types.hpp"
#include "esvo/sim/event_camera.hpp"
#include "esvo/sim/options.hpp"
#include "esvo/sim/rig.hpp"
#include "esvo/sim/scene.hpp"
#include "esvo/sim/trajectory.hpp"

namespace esvo::sim {

class EventSink {
 public:
  virtual ~EventSink() = default;
  // Events of one render step (t in µs from the sequence start), each camera sorted by time; the
  // steps arrive in increasing time.
  virtual void write(const EventChunk& left, const EventChunk& right) = 0;
};

// Collects everything in memory (tests, small sequences).
class MemorySink final : public EventSink {
 public:
  void write(const EventChunk& left, const EventChunk& right) override {
    left_.append(left, 0, left.size());
    right_.append(right, 0, right.size());
  }
  [[nodiscard]] const EventChunk& left() const noexcept { return left_; }
  [[nodiscard]] const EventChunk& right() const noexcept { return right_; }

 private:
  EventChunk left_, right_;
};

struct SimStats {
  std::uint64_t events_left = 0;
  std::uint64_t events_right = 0;
  std::uint64_t render_steps = 0;
  std::int64_t duration_us = 0;
  std::int64_t max_step_us = 0;     // largest global render step taken
  std::uint64_t pixel_renders = 0;  // both cameras (tiles are rendered only when needed)
};

class Simulator {
 public:
  // Throws ConfigError for inconsistent options (e.g. min_step_us > max_step_us).
  Simulator(const SimOptions& options, std::uint64_t seed);

  [[nodiscard]] const SimOptions& options() const noexcept { return options_; }
  [[nodiscard]] std::uint64_t seed() const noexcept { return seed_; }
  [[nodiscard]] const Scene& scene() const noexcept { return *scene_; }
  [[nodiscard]] const Trajectory& trajectory() const noexcept { return *trajectory_; }
  [[nodiscard]] const RigCalibration& rig() const noexcept { return rig_; }
  [[nodiscard]] std::int64_t duration_us() const noexcept { return duration_us_; }

  // Pose of the raw right camera: T_world_right = T_world_left · T_right_left⁻¹.
  [[nodiscard]] SE3 right_pose(std::int64_t t_us) const;

  // Runs the whole sequence into `sink`; `progress` (optional) gets the simulated time fraction.
  SimStats run(EventSink& sink, ProgressSink* progress = nullptr);

 private:
  SimOptions options_;
  std::uint64_t seed_;
  std::int64_t duration_us_;
  std::unique_ptr<Scene> scene_;
  std::unique_ptr<Trajectory> trajectory_;
  RigCalibration rig_;
};

// Ground-truth sample times: k / gt_rate_hz for every k with t <= duration (µs from the start).
[[nodiscard]] std::vector<std::int64_t> ground_truth_times(const SimOptions& options);
// Sum of |Δposition| over consecutive poses.
[[nodiscard]] double path_length_m(const std::vector<SE3>& poses);

}  // namespace esvo::sim
