// Acceptance tests of the simulator's geometry and event model (issue 4): a straight edge moving at a
// known speed, a known 3D corner projected with the ground-truth poses, noise statistics, and the
// properties of the trajectories and scenes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "esvo/sim/presets.hpp"
#include "esvo/sim/simulator.hpp"

namespace esvo::sim {
namespace {

// Edge at world x = 0 on the plane Z = 2 m (bright for x >= 0); the camera translates along +x at v,
// so the edge's image column is u(t) = cx + f (x_edge - b - v t) / Z (b: the camera's x offset).
// Every event must be a brightening (+1) at a pixel whose centre is within (box half-width 0.5 px +
// render-step motion) of the edge at the event time, and every pixel the edge sweeps must fire.
TEST(SimEvents, MovingEdgeGivesEventsAtPredictedPixelsAndTimes) {
  SimOptions o = preset_options("unit_edge", 1.0, 0);
  const double v = 0.5, Z = o.scene.plane_depth_m;
  o.trajectory.velocity_mps = {v, 0.0, 0.0};
  Simulator sim(o, 7);
  MemorySink sink;
  (void)sim.run(sink);
  const PinholeIntrinsics K = sim.rig().rig.left.intrinsics();
  const double speed_px = K.fx * v / Z;  // 25 px/s
  const double tol_px = 0.5 + o.events.max_motion_px + 1e-6;
  for (int cam = 0; cam < 2; ++cam) {
    const EventChunk& ev = cam == 0 ? sink.left() : sink.right();
    // The right camera sits at +baseline along x.
    const double b = cam == 0 ? 0.0 : sim.rig().rig.baseline_m;
    ASSERT_GT(ev.size(), 1000U);
    std::map<std::pair<int, int>, int> per_pixel;
    for (std::size_t i = 0; i < ev.size(); ++i) {
      const double t = static_cast<double>(ev.t_us[i]) * 1e-6;
      const double u_edge = K.cx + K.fx * (0.0 - b - v * t) / Z;
      ASSERT_EQ(ev.polarity[i], 1) << "event " << i;
      ASSERT_LE(std::abs(ev.x[i] - u_edge), tol_px) << "cam " << cam << " event " << i << " t=" << t;
      if (i > 0) {
        ASSERT_GE(ev.t_us[i], ev.t_us[i - 1]);
      }
      ++per_pixel[{ev.x[i], ev.y[i]}];
    }
    // Every pixel of the columns swept (away from the ends) fired, each about log(9)/0.25 ~ 8-9 times.
    const double u_start = K.cx - K.fx * b / Z, u_end = u_start - speed_px * 1.0;
    const int height = sim.rig().rig.left.size().height_px;
    for (int u = static_cast<int>(std::ceil(u_end)) + 1; u <= static_cast<int>(std::floor(u_start)) - 1; ++u) {
      for (int y = 0; y < height; ++y) {
        const auto it = per_pixel.find({u, y});
        ASSERT_NE(it, per_pixel.end()) << "no event at (" << u << ", " << y << ") cam " << cam;
        EXPECT_GE(it->second, 7);
        EXPECT_LE(it->second, 10);
      }
    }
  }
}

double point_line_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 d = (b - a).normalized();
  const Vec2 r = p - a;
  return std::abs(r.x() * d.y() - r.y() * d.x());
}

// The bright square's corners (known 3D points) projected with the ground-truth pose land on the
// events: the nearest event is within 1 px, events near the corner lie on the two projected edges,
// and none lies beyond the corner.
TEST(SimEvents, ProjectedCornersLandOnTheirEvents) {
  SimOptions o = preset_options("unit_square", 1.0, 0);
  o.trajectory.velocity_mps = {0.3, -0.1, 0.2};
  o.trajectory.angular_velocity_radps = {0.05, 0.1, 0.2};
  o.events.max_motion_px = 0.2;
  Simulator sim(o, 3);
  MemorySink sink;
  (void)sim.run(sink);
  const EventChunk& ev = sink.left();
  ASSERT_GT(ev.size(), 1000U);
  const double h = 0.5 * o.scene.square_size_m, Z = o.scene.plane_depth_m;
  const Vec3 corners[4] = {{-h, -h, Z}, {h, -h, Z}, {h, h, Z}, {-h, h, Z}};
  const CameraModel& cam = sim.rig().rig.left;
  int checked = 0;
  auto project_all = [&](std::int64_t t, Vec2* px) {
    const SE3 T_cam_world = sim.trajectory().pose(t).inverse();
    for (int c = 0; c < 4; ++c) px[c] = *cam.project(T_cam_world * corners[c]);
  };
  for (int k = 1; k <= 9; ++k) {
    const std::int64_t t = k * 100'000;
    // Events of a +-20 ms window near the corner, each compared with the corner projected with the
    // ground-truth pose at the event's own time.
    const auto lo = std::lower_bound(ev.t_us.begin(), ev.t_us.end(), t - 20'000) - ev.t_us.begin();
    const auto hi = std::lower_bound(ev.t_us.begin(), ev.t_us.end(), t + 20'000) - ev.t_us.begin();
    Vec2 px_t[4];
    project_all(t, px_t);
    for (int c = 0; c < 4; ++c) {
      if (!cam.in_image(px_t[c], 8.0)) continue;
      double nearest = 1e9;
      int near_count = 0, on_edges = 0;
      double beyond = -1e9;
      for (auto i = lo; i < hi; ++i) {
        const auto ii = static_cast<std::size_t>(i);
        const Vec2 e(ev.x[ii], ev.y[ii]);
        if ((e - px_t[c]).norm() > 8.0) continue;
        Vec2 px[4];
        project_all(ev.t_us[ii], px);
        const Vec2 centre = 0.25 * (px[0] + px[1] + px[2] + px[3]);
        const Vec2 out_dir = (px[c] - centre).normalized();
        const double d = (e - px[c]).norm();
        nearest = std::min(nearest, d);
        if (d > 6.0) continue;
        ++near_count;
        const double dl =
            std::min(point_line_distance(e, px[c], px[(c + 3) % 4]), point_line_distance(e, px[c], px[(c + 1) % 4]));
        if (dl <= 1.0) ++on_edges;
        beyond = std::max(beyond, (e - px[c]).dot(out_dir));
      }
      ASSERT_GT(near_count, 5) << "corner " << c << " at t=" << t;
      EXPECT_LT(nearest, 1.0) << "corner " << c << " at t=" << t;
      EXPECT_GE(on_edges, 0.9 * near_count) << "corner " << c << " at t=" << t;
      EXPECT_LT(beyond, 1.0) << "corner " << c << " at t=" << t;
      EXPECT_GT(beyond, -1.0) << "corner " << c << " at t=" << t;
      ++checked;
    }
  }
  EXPECT_GE(checked, 20);
}

// A static camera sees only background noise (Poisson, noise_rate_hz per pixel) and hot pixels.
TEST(SimEvents, StaticSceneGivesOnlyNoiseAtTheConfiguredRates) {
  SimOptions o = preset_options("unit_edge", 1.0, 0);
  o.trajectory.velocity_mps = {0.0, 0.0, 0.0};
  o.events.noise_rate_hz = 2.0;
  o.events.num_hot_pixels = 3;
  o.events.hot_pixel_rate_hz = 300.0;
  Simulator sim(o, 9);
  MemorySink sink;
  (void)sim.run(sink);
  const double pixels = 120.0 * 90.0;
  for (const EventChunk* ev : {&sink.left(), &sink.right()}) {
    const double expected = pixels * 2.0 + 3 * 300.0;
    EXPECT_NEAR(static_cast<double>(ev->size()), expected, 5.0 * std::sqrt(expected));
    std::map<int, int> per_pixel;
    for (std::size_t i = 0; i < ev->size(); ++i) ++per_pixel[ev->y[i] * 120 + ev->x[i]];
    int hot = 0;
    for (const auto& [idx, n] : per_pixel) hot += n > 100 ? 1 : 0;
    EXPECT_EQ(hot, 3);
  }
}

TEST(SimTrajectory, TestMotionsAreExact) {
  SimOptions o = preset_options("unit_edge", 1.0, 0);
  o.trajectory.kind = TrajectoryKind::Translation;
  o.trajectory.velocity_mps = {0.1, -0.2, 0.3};
  o.trajectory.angular_velocity_radps = {0.5, 0.5, 0.5};  // ignored by translation
  Simulator a(o, 1);
  const SE3 T = a.trajectory().pose(2'000'000);
  EXPECT_NEAR((T.translation() - Vec3(0.2, -0.4, 0.6)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(T.so3().angle(), 0.0, 1e-12);
  EXPECT_NEAR((a.trajectory().twist(500'000).head<3>() - Vec3(0.1, -0.2, 0.3)).norm(), 0.0, 1e-9);
  o.trajectory.kind = TrajectoryKind::Rotation;
  Simulator b(o, 1);
  EXPECT_NEAR(b.trajectory().pose(1'000'000).translation().norm(), 0.0, 1e-12);
  EXPECT_NEAR(b.trajectory().pose(1'000'000).so3().angle(), std::sqrt(0.75), 1e-9);
}

TEST(SimTrajectory, SeedChangesSceneAndTrajectoryDeterministically) {
  const SimOptions o = preset_options("mvsec_indoor_flying", 10.0, 0);
  Simulator a(o, 1), b(o, 1), c(o, 2);
  EXPECT_EQ(a.trajectory().pose(3'000'000).matrix(), b.trajectory().pose(3'000'000).matrix());
  EXPECT_GT((a.trajectory().pose(3'000'000).translation() - c.trajectory().pose(3'000'000).translation()).norm(), 1e-3);
  ASSERT_EQ(a.scene().quads().size(), b.scene().quads().size());
  EXPECT_EQ(a.scene().quads().back().origin, b.scene().quads().back().origin);
  EXPECT_NE(a.scene().quads().back().origin, c.scene().quads().back().origin);
}

TEST(SimTrajectory, DroneFliesAtIndoorSpeedsAndHovers) {
  const SimOptions o = preset_options("mvsec_indoor_flying", 20.0, 0);
  Simulator sim(o, 4);
  const auto& hovers = sim.trajectory().hover_intervals();
  ASSERT_GE(hovers.size(), 1U);
  double moving_sum = 0.0, max_speed = 0.0;
  int moving_n = 0;
  const double ramp_us = o.trajectory.hover_ramp_s * 1e6;
  for (std::int64_t t = 0; t <= 20'000'000; t += 20'000) {
    const double speed = sim.trajectory().twist(t).head<3>().norm();
    bool in_hover = false, near_hover = false;
    for (const TimeWindow& w : hovers) {
      in_hover |= t >= w.begin_us && t <= w.end_us;
      near_hover |= t >= w.begin_us - ramp_us && t <= w.end_us + ramp_us;
    }
    if (in_hover) {
      EXPECT_LT(speed, 0.02) << t;
      EXPECT_LT(sim.trajectory().twist(t).tail<3>().norm(), 0.01) << t;
    } else if (!near_hover) {
      moving_sum += speed;
      ++moving_n;
      max_speed = std::max(max_speed, speed);
    }
    // Inside the room, away from the walls.
    const Vec3 p = sim.trajectory().pose(t).translation();
    EXPECT_LT(std::abs(p.x()), 0.5 * o.scene.room_width_m - 0.8);
    EXPECT_LT(std::abs(p.y()), 0.5 * o.scene.room_length_m - 0.8);
    EXPECT_GT(p.z(), 0.5);
    EXPECT_LT(p.z(), o.scene.room_height_m - 0.5);
  }
  const double mean = moving_sum / moving_n;
  EXPECT_GT(mean, 0.2);
  EXPECT_LT(mean, 1.0);
  EXPECT_LT(max_speed, 1.6);
}

TEST(SimTrajectory, CarDrivesAt5To15MetresPerSecondWithTurns) {
  const SimOptions o = preset_options("dsec_driving", 60.0, 0);
  Simulator sim(o, 4);
  double yaw_change = 0.0;
  Vec3 prev_fwd = sim.trajectory().pose(0).rotation_matrix().col(2);
  for (std::int64_t t = 0; t <= 60'000'000; t += 100'000) {
    const double speed = sim.trajectory().twist(t).head<3>().norm();
    EXPECT_GT(speed, 4.5) << t;
    EXPECT_LT(speed, 15.5) << t;
    const SE3 T = sim.trajectory().pose(t);
    EXPECT_NEAR(T.translation().z(), o.trajectory.camera_height_m, 0.1);
    const Vec3 fwd = T.rotation_matrix().col(2);
    yaw_change += std::abs(std::atan2(prev_fwd.cross(fwd).z(), prev_fwd.dot(fwd)));
    prev_fwd = fwd;
  }
  EXPECT_GT(yaw_change, 1.0);  // at least one real turn in a minute
}

// Depth statistics of what the cameras see, from the trajectories' own poses.
double median_depth(const Simulator& sim, int steps, double* out_of_range_fraction, double lo, double hi) {
  std::vector<double> depths;
  const CameraModel& cam = sim.rig().rig.left;
  for (int k = 0; k < steps; ++k) {
    const SE3 T = sim.trajectory().pose(sim.duration_us() * k / steps);
    for (int y = 5; y < cam.size().height_px; y += 20) {
      for (int x = 5; x < cam.size().width_px; x += 20) {
        const Vec3 d = T.so3() * cam.unproject(Vec2(x, y))->normalized();
        double intensity = 0.0;
        const double lambda = sim.scene().cast(T.translation(), d, 0.004, &intensity);
        if (std::isfinite(lambda)) depths.push_back(lambda);
      }
    }
  }
  std::sort(depths.begin(), depths.end());
  std::size_t out = 0;
  for (double d : depths) out += (d < lo || d > hi) ? 1U : 0U;
  *out_of_range_fraction = static_cast<double>(out) / static_cast<double>(depths.size());
  return depths[depths.size() / 2];
}

TEST(SimScene, RoomDepthsAreMvsecLikeAndStreetDepthsDsecLike) {
  double outside = 0.0;
  Simulator room(preset_options("mvsec_indoor_flying", 20.0, 0), 2);
  const double m_room = median_depth(room, 20, &outside, 0.3, 8.0);
  EXPECT_GT(m_room, 1.0);
  EXPECT_LT(m_room, 6.0);
  EXPECT_LT(outside, 0.02);
  Simulator street(preset_options("dsec_driving", 20.0, 0), 2);
  const double m_street = median_depth(street, 20, &outside, 1.5, 150.0);
  EXPECT_GT(m_street, 3.0);
  EXPECT_LT(m_street, 60.0);
}

}  // namespace
}  // namespace esvo::sim
