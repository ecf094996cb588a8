#include "esvo/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>

namespace esvo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

template <typename S>
double sum_sines(const std::vector<S>& sines, double x) {
  double v = 0.0;
  for (const S& s : sines) v += s.amp * std::sin(s.freq * x + s.phase);
  return v;
}

Mat3 rz(double a) {
  Mat3 R;
  R << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return R;
}
Mat3 ry(double a) {
  Mat3 R;
  R << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return R;
}
Mat3 rx(double a) {
  Mat3 R;
  R << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return R;
}

// Camera axes (x right, y down, z forward) in a body frame (x forward, y left, z up).
Mat3 camera_in_body() {
  Mat3 R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

// ∫_0^x of the raised-cosine ramp (1 - cos(π u / r)) / 2, for 0 <= x <= r.
double ramp_integral(double x, double r) { return 0.5 * x - r / (2.0 * kPi) * std::sin(kPi * x / r); }

}  // namespace

Trajectory::Trajectory(const TrajectoryOptions& options, std::int64_t duration_us, const Scene& scene,
                       std::uint64_t seed)
    : options_(options), duration_us_(duration_us), street_(&scene.street()) {
  Rng rng = Rng::derive(seed, "sim/trajectory");
  const double duration_s = static_cast<double>(duration_us) * 1e-6;
  if (options.kind == TrajectoryKind::Drone) {
    const SceneOptions& so = scene.options();
    const double ax = scene.options().kind == SceneKind::Room ? 0.22 * so.room_width_m : 1.0;
    const double ay = scene.options().kind == SceneKind::Room ? 0.22 * so.room_length_m : 1.0;
    auto make = [&rng](std::vector<Sine>* out, double total_amp, double f_lo, double f_hi) {
      const double w0 = rng.uniform(0.45, 0.65);
      const double w1 = 1.0 - w0;
      out->push_back({total_amp * w0, rng.uniform(f_lo, f_hi), rng.uniform(0.0, 2.0 * kPi)});
      out->push_back({total_amp * w1, rng.uniform(1.7 * f_lo, 1.9 * f_hi), rng.uniform(0.0, 2.0 * kPi)});
    };
    make(&px_, ax, 0.25, 0.45);
    make(&py_, ay, 0.2, 0.4);
    make(&pz_, 0.3, 0.3, 0.6);
    z0_ = scene.options().kind == SceneKind::Room ? std::min(1.5, 0.5 * so.room_height_m) : 0.0;
    // Yaw: amplitude chosen so that the peak rate is ~yaw_rate_radps.
    const double fy = rng.uniform(0.2, 0.35);
    yaw_.push_back({options.yaw_rate_radps / fy * 0.7, fy, rng.uniform(0.0, 2.0 * kPi)});
    const double fy2 = rng.uniform(0.6, 0.9);
    yaw_.push_back({options.yaw_rate_radps / fy2 * 0.3, fy2, rng.uniform(0.0, 2.0 * kPi)});
    yaw0_ = rng.uniform(-kPi, kPi);
    make(&pitch_, options.tilt_rad, 0.3, 0.8);
    make(&roll_, options.tilt_rad, 0.3, 0.8);
    // Scale the warp rate so that the mean speed (outside hovers) is speed_mps.
    double path = 0.0;
    Vec3 prev(sum_sines(px_, 0.0), sum_sines(py_, 0.0), sum_sines(pz_, 0.0));
    const double horizon = std::max(duration_s, 10.0);
    const int n = 2000;
    for (int i = 1; i <= n; ++i) {
      const double s = horizon * i / n;
      const Vec3 p(sum_sines(px_, s), sum_sines(py_, s), sum_sines(pz_, s));
      path += (p - prev).norm();
      prev = p;
    }
    const double mean_speed = path / horizon;
    rate_scale_ = mean_speed > 1e-9 ? options.speed_mps / mean_speed : 1.0;
    // Hovers evenly spread.
    for (int i = 0; i < options.num_hovers; ++i) {
      const double c = duration_s * (i + 1.0) / (options.num_hovers + 1.0);
      const double a = c - 0.5 * options.hover_duration_s;
      const double b = c + 0.5 * options.hover_duration_s;
      if (a - options.hover_ramp_s < 0.0 || b + options.hover_ramp_s > duration_s || b <= a) continue;
      hovers_.push_back(
          {static_cast<std::int64_t>(std::llround(a * 1e6)), static_cast<std::int64_t>(std::llround(b * 1e6))});
    }
  } else if (options.kind == TrajectoryKind::Car) {
    const double var = options.speed_variation;
    const double w0 = rng.uniform(0.5, 0.7);
    speed_.push_back({var * w0, rng.uniform(0.15, 0.3), rng.uniform(0.0, 2.0 * kPi)});
    speed_.push_back({var * (1.0 - w0), rng.uniform(0.4, 0.7), rng.uniform(0.0, 2.0 * kPi)});
    sway_.push_back({0.4, rng.uniform(0.1, 0.2), rng.uniform(0.0, 2.0 * kPi)});
    bump_.push_back({options.tilt_rad, rng.uniform(0.8, 1.5), rng.uniform(0.0, 2.0 * kPi)});
    bump_.push_back({0.5 * options.tilt_rad, rng.uniform(2.0, 3.5), rng.uniform(0.0, 2.0 * kPi)});
    roll_.push_back({0.7 * options.tilt_rad, rng.uniform(0.5, 1.2), rng.uniform(0.0, 2.0 * kPi)});
    s0_ = 20.0;
  }
}

double Trajectory::warped_time(double t) const noexcept {
  // s(t) = t - (1 - ε) H(t), H = ∫ h, h = 1 in hover cores with raised-cosine ramps of length r.
  constexpr double kEps = 0.01;
  const double r = options_.hover_ramp_s;
  double H = 0.0;
  for (const TimeWindow& w : hovers_) {
    const double a = static_cast<double>(w.begin_us) * 1e-6, b = static_cast<double>(w.end_us) * 1e-6;
    if (t <= a - r) break;
    if (t < a) {
      H += ramp_integral(t - (a - r), r);
      break;
    }
    H += 0.5 * r;
    if (t < b) {
      H += t - a;
      break;
    }
    H += b - a;
    if (t < b + r) {
      // ramp down: ∫ (1 - rampup) = x - rampup_integral
      H += (t - b) - ramp_integral(t - b, r);
      break;
    }
    H += 0.5 * r;
  }
  return rate_scale_ * (t - (1.0 - kEps) * H);
}

SE3 Trajectory::drone_pose(double t) const {
  const double s = warped_time(t);
  const Vec3 p(sum_sines(px_, s), sum_sines(py_, s), z0_ + sum_sines(pz_, s));
  const double yaw = yaw0_ + sum_sines(yaw_, s);
  const double pitch = sum_sines(pitch_, s);
  const double roll = sum_sines(roll_, s);
  const Mat3 R = rz(yaw) * ry(pitch) * rx(roll) * camera_in_body();
  return SE3(SO3::from_matrix(R, 1e-9), p);
}

SE3 Trajectory::car_pose(double t) const {
  // s(t) = s0 + speed (t + Σ a_k (cos φ_k - cos(ω_k t + φ_k)) / ω_k)
  double s = t;
  for (const Sine& k : speed_) s += k.amp * (std::cos(k.phase) - std::cos(k.freq * t + k.phase)) / k.freq;
  s = s0_ + options_.speed_mps * s;
  const double h = street_->heading(s);
  const Vec2 c = street_->position(s);
  const Vec2 n(-std::sin(h), std::cos(h));
  const Vec2 xy = c + sum_sines(sway_, t) * n;
  const double pitch = sum_sines(bump_, t);
  const double roll = sum_sines(roll_, t);
  const Mat3 R = rz(h) * ry(pitch) * rx(roll) * camera_in_body();
  return SE3(SO3::from_matrix(R, 1e-9),
             Vec3(xy.x(), xy.y(), options_.camera_height_m + 0.02 * sum_sines(bump_, 1.3 * t)));
}

SE3 Trajectory::pose(std::int64_t t_us) const {
  const double t = static_cast<double>(t_us) * 1e-6;
  switch (options_.kind) {
    case TrajectoryKind::Drone:
      return drone_pose(t);
    case TrajectoryKind::Car:
      return car_pose(t);
    case TrajectoryKind::Translation:
    case TrajectoryKind::Rotation:
    case TrajectoryKind::ConstantVelocity: {
      Vec6 xi = Vec6::Zero();
      auto get = [](const std::vector<double>& v, std::size_t i) { return i < v.size() ? v[i] : 0.0; };
      if (options_.kind != TrajectoryKind::Rotation) {
        for (int i = 0; i < 3; ++i) xi[i] = get(options_.velocity_mps, static_cast<std::size_t>(i));
      }
      if (options_.kind != TrajectoryKind::Translation) {
        for (int i = 0; i < 3; ++i) xi[3 + i] = get(options_.angular_velocity_radps, static_cast<std::size_t>(i));
      }
      return SE3::exp(t * xi);
    }
  }
  return SE3();
}

Vec6 Trajectory::twist(std::int64_t t_us) const {
  constexpr std::int64_t kH = 50;
  const SE3 a = pose(t_us - kH), b = pose(t_us + kH);
  return (a.inverse() * b).log() / (2.0 * static_cast<double>(kH) * 1e-6);
}

}  // namespace esvo::sim
