#pragma once
// One simulated event camera: renders the scene's log intensity at every pixel of the raw
// (distorted) sensor and turns the changes between two renders into events.
//
// Speed: the per-pixel rays of the raw camera (unit directions, angular pixel size) are computed
// once; a render only transforms the quads into the camera frame, culls them per 16x16 tile (tile
// cone against the quad's cone of view: the four edge planes through the camera centre), and
// intersects each pixel's ray with the few remaining candidates. Per-pixel state lives in flat arrays.
//
// Events of one step (t0, t1] are returned sorted by (t_us, pixel index, polarity).

#include <cstdint>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/common/types.hpp"
#include "esvo/geometry/camera.hpp"
#include "esvo/sim/options.hpp"
#include "esvo/sim/scene.hpp"

namespace esvo::sim {

class EventCamera {
 public:
  // `camera_index` (0 left, 1 right) selects the seed substreams of thresholds, hot pixels and noise.
  EventCamera(const CameraModel& camera, const EventModelOptions& options, std::uint64_t seed, int camera_index);

  // First render at t_us: sets every pixel's reference level (with a random phase within the
  // thresholds, so that the first events do not all fire together) and produces no events.
  void reset(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::int64_t t_us);

  // Renders at t1_us (> previous time) and appends the events of (t_prev, t1] to `out`, sorted.
  void step(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::int64_t t1_us,
            std::uint64_t step_index, EventChunk* out);

  // Upper bound of the image motion at the last render [px/s], from the twist passed and the depth
  // at every pixel: max_p px_per_rad_p (|ω × d_p| + |v_⊥,p| / depth_p).
  [[nodiscard]] double max_motion_px_per_s() const noexcept { return max_rate_; }
  // Log intensity of the last render (row-major), for tests and debugging.
  [[nodiscard]] const std::vector<float>& log_intensity() const noexcept { return L_prev_; }
  [[nodiscard]] const CameraModel& camera() const noexcept { return camera_; }
  [[nodiscard]] const std::vector<std::uint32_t>& hot_pixels() const noexcept { return hot_pixels_; }

 private:
  struct RawEvent {
    std::int64_t t_us;
    std::uint32_t idx;
    std::int8_t polarity;
  };
  void render(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::vector<float>* L_out);

  CameraModel camera_;
  EventModelOptions options_;
  std::uint64_t seed_;
  int camera_index_;
  int width_ = 0, height_ = 0;
  // per pixel (row-major)
  std::vector<double> ray_x_, ray_y_, ray_z_;  // unit direction in the camera frame
  std::vector<float> alpha_;                    // angular pixel size [rad]
  std::vector<float> L_prev_, L_new_, L_ref_, c_pos_, c_neg_;
  std::vector<std::int64_t> last_event_us_;
  std::vector<std::uint32_t> hot_pixels_;
  // tiles
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<Vec3> tile_axis_;
  std::vector<double> tile_sin_;
  // scratch
  std::vector<RawEvent> events_;
  std::vector<int> candidates_;
  std::vector<int> tile_offsets_;
  std::int64_t t_prev_us_ = 0;
  double max_rate_ = 0.0;
};

// Poisson deviate (inversion below λ = 30, rounded normal approximation above).
[[nodiscard]] std::uint64_t poisson(Rng& rng, double lambda);

}  // namespace esvo::sim
