#pragma once
// One simulated event camera: renders the scene's log intensity at every pixel of the raw
// (distorted) sensor and turns the changes between two renders into events.
//
// Speed: the per-pixel rays of the raw camera (unit directions, angular pixel size) are computed
// once; a render only transforms the quads into the camera frame, culls them per 16x16 tile (tile
// cone against the quad's cone of view: the four edge planes through the camera centre), and
// intersects each pixel's ray with the few remaining candidates. Per-pixel state lives in flat arrays.
//
// Adaptive step per tile: every tile keeps the time of its last render and its image-motion bound
// (px/s, max over its pixels of px_per_rad (|ω × d| + |v_⊥| / depth)). At a global step t1 a tile is
// rendered only if waiting for the next global step would move its pixels by more than
// max_motion_px (or at the end of the sequence); its events are interpolated over its own interval
// (t_last, t1]. Slow regions (sky, far facades) are therefore rendered less often than the near
// ground. Events are released in time order once every tile has been rendered past them.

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

  // Global step to t1_us (> previous step time) with the pose and twist at t1. `next_dt_us` is the
  // expected length of the following step (a tile is rendered now if it could not wait for it);
  // `last` renders every tile and releases all pending events. Appends the released events (sorted by
  // time, then pixel index, then polarity) to `out`.
  void step(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::int64_t t1_us,
            std::int64_t next_dt_us, bool last, std::uint64_t step_index, EventChunk* out);

  // Largest image-motion bound over the tiles [px/s] (each from the tile's last render).
  [[nodiscard]] double max_motion_px_per_s() const noexcept;
  // Log intensity of the last render of every pixel (row-major), for tests and debugging.
  [[nodiscard]] const std::vector<float>& log_intensity() const noexcept { return L_prev_; }
  [[nodiscard]] const CameraModel& camera() const noexcept { return camera_; }
  [[nodiscard]] const std::vector<std::uint32_t>& hot_pixels() const noexcept { return hot_pixels_; }
  // Pixel renders so far (for benchmarks).
  [[nodiscard]] std::uint64_t pixel_renders() const noexcept { return pixel_renders_; }

 private:
  struct RawEvent {
    std::int64_t t_us;
    std::uint32_t idx;
    std::int8_t polarity;
  };
  // Renders the tiles flagged in `render_tile` into L_new_ and updates their motion bounds.
  void render(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, const std::vector<char>& render_tile);
  void emit_crossings(int tile, std::int64_t t0, std::int64_t t1);

  CameraModel camera_;
  EventModelOptions options_;
  std::uint64_t seed_;
  int camera_index_;
  int width_ = 0, height_ = 0;
  // per pixel (row-major)
  std::vector<double> ray_x_, ray_y_, ray_z_;  // unit direction in the camera frame
  std::vector<float> alpha_;                   // angular pixel size [rad]
  std::vector<float> L_prev_, L_new_, L_ref_, c_pos_, c_neg_;
  std::vector<std::int64_t> last_event_us_;
  std::vector<std::uint32_t> hot_pixels_;
  // tiles
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<Vec3> tile_axis_;
  std::vector<double> tile_sin_;
  std::vector<std::int64_t> tile_t_last_;
  std::vector<double> tile_rate_;
  std::vector<char> tile_flag_;
  Vec3 fov_axis_ = Vec3::UnitZ();
  double fov_cos_ = -1.0;
  // scratch
  std::vector<RawEvent> events_, pending_, merged_;
  std::vector<int> candidates_;
  std::vector<int> tile_offsets_;
  std::int64_t t_prev_us_ = 0;
  std::uint64_t pixel_renders_ = 0;
};

// Poisson deviate (inversion below λ = 30, rounded normal approximation above).
[[nodiscard]] std::uint64_t poisson(Rng& rng, double lambda);

}  // namespace esvo::sim
