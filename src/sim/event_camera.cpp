#include "esvo/sim/event_camera.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace esvo::sim {
namespace {

constexpr int kTile = 16;

struct QuadCam {
  Vec3 n;         // normal (camera frame)
  double h;       // n · origin (< 0: camera on the visible side)
  Vec3 u, v;      // edge directions
  double ou, ov;  // origin · u, origin · v
  double size_u, size_v;
  double dmin;   // lower bound of the distance to any point of the quad
  Vec3 edge[4];  // inward edge-plane normals (unit) of the quad's cone of view
};

}  // namespace

std::uint64_t poisson(Rng& rng, double lambda) {
  if (!(lambda > 0.0)) return 0;
  if (lambda < 30.0) {
    const double limit = std::exp(-lambda);
    double p = 1.0;
    std::uint64_t k = 0;
    for (;;) {
      p *= rng.uniform01();
      if (p <= limit) return k;
      ++k;
    }
  }
  const double x = std::round(lambda + std::sqrt(lambda) * rng.normal());
  return x > 0.0 ? static_cast<std::uint64_t>(x) : 0;
}

EventCamera::EventCamera(const CameraModel& camera, const EventModelOptions& options, std::uint64_t seed,
                         int camera_index)
    : camera_(camera), options_(options), seed_(seed), camera_index_(camera_index) {
  width_ = camera.size().width_px;
  height_ = camera.size().height_px;
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  ray_x_.resize(n);
  ray_y_.resize(n);
  ray_z_.resize(n);
  alpha_.resize(n);
  auto ray_at = [&](double x, double y) -> Vec3 {
    const auto r = camera.unproject(Vec2(x, y));
    if (!r) return Vec3(0.0, 0.0, 1.0);  // cannot happen for the sensor's own pixels with sane models
    return r->normalized();
  };
  // Rays through the pixel corners (one unprojection per corner, shared by four pixels) give the
  // angular pixel size: sqrt of the product of the mean side angles.
  const auto wc = static_cast<std::size_t>(width_ + 1);
  std::vector<Vec3> corner(wc * static_cast<std::size_t>(height_ + 1));
  for (int y = 0; y <= height_; ++y) {
    for (int x = 0; x <= width_; ++x)
      corner[static_cast<std::size_t>(y) * wc + static_cast<std::size_t>(x)] = ray_at(x - 0.5, y - 0.5);
  }
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      const std::size_t i =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      const Vec3 d = ray_at(x, y);
      ray_x_[i] = d.x();
      ray_y_[i] = d.y();
      ray_z_[i] = d.z();
      const std::size_t c00 = static_cast<std::size_t>(y) * wc + static_cast<std::size_t>(x);
      const double sx =
          0.5 * ((corner[c00 + 1] - corner[c00]).norm() + (corner[c00 + wc + 1] - corner[c00 + wc]).norm());
      const double sy =
          0.5 * ((corner[c00 + wc] - corner[c00]).norm() + (corner[c00 + wc + 1] - corner[c00 + 1]).norm());
      alpha_[i] = static_cast<float>(std::sqrt(sx * sy));
    }
  }
  // Tiles: axis = normalised mean ray, half-angle = max angle to a ray of the tile (+ margin).
  tiles_x_ = (width_ + kTile - 1) / kTile;
  tiles_y_ = (height_ + kTile - 1) / kTile;
  tile_axis_.resize(static_cast<std::size_t>(tiles_x_ * tiles_y_));
  tile_sin_.resize(tile_axis_.size());
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      Vec3 acc = Vec3::Zero();
      const int x1 = std::min(width_, (tx + 1) * kTile), y1 = std::min(height_, (ty + 1) * kTile);
      for (int y = ty * kTile; y < y1; ++y) {
        for (int x = tx * kTile; x < x1; ++x) {
          const std::size_t i =
              static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
          acc += Vec3(ray_x_[i], ray_y_[i], ray_z_[i]);
        }
      }
      const Vec3 axis = acc.normalized();
      double min_cos = 1.0;
      for (int y = ty * kTile; y < y1; ++y) {
        for (int x = tx * kTile; x < x1; ++x) {
          const std::size_t i =
              static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
          min_cos = std::min(min_cos, axis.dot(Vec3(ray_x_[i], ray_y_[i], ray_z_[i])));
        }
      }
      const double beta = std::acos(std::clamp(min_cos, -1.0, 1.0)) + 1e-3;
      const auto t = static_cast<std::size_t>(ty * tiles_x_ + tx);
      tile_axis_[t] = axis;
      tile_sin_[t] = std::sin(std::min(beta, 1.5));
    }
  }
  tile_t_last_.assign(tile_axis_.size(), 0);
  tile_rate_.assign(tile_axis_.size(), 0.0);
  tile_flag_.assign(tile_axis_.size(), 1);
  // Whole field of view: cone around the optical axis through the widest ray.
  double min_cos = 1.0;
  for (std::size_t i = 0; i < n; ++i) min_cos = std::min(min_cos, ray_z_[i]);
  fov_axis_ = Vec3::UnitZ();
  fov_cos_ = min_cos;
  // Thresholds per pixel and polarity; hot pixels.
  Rng rng = Rng::derive(seed, "sim/events/thresholds", static_cast<std::uint64_t>(camera_index));
  c_pos_.resize(n);
  c_neg_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    c_pos_[i] = static_cast<float>(
        std::max(options.min_threshold, options.threshold_pos + options.threshold_sigma * rng.normal()));
    c_neg_[i] = static_cast<float>(
        std::max(options.min_threshold, options.threshold_neg + options.threshold_sigma * rng.normal()));
  }
  Rng hot = Rng::derive(seed, "sim/events/hot_pixels", static_cast<std::uint64_t>(camera_index));
  for (int k = 0; k < options.num_hot_pixels; ++k) {
    hot_pixels_.push_back(hot.uniform_index(static_cast<std::uint32_t>(n)));
  }
  std::sort(hot_pixels_.begin(), hot_pixels_.end());
  hot_pixels_.erase(std::unique(hot_pixels_.begin(), hot_pixels_.end()), hot_pixels_.end());
  L_prev_.assign(n, 0.0F);
  L_new_.assign(n, 0.0F);
  L_ref_.assign(n, 0.0F);
  last_event_us_.assign(n, std::numeric_limits<std::int64_t>::min() / 2);
}

namespace {

// The scene's quads in the camera frame (x_cam = R x_world + t) that face the camera and may fall in
// its field of view (half-angle fov_angle), with their scene indices.
void cull_quads(const Scene& scene, const Mat3& R, const Vec3& t, double fov_angle, std::vector<QuadCam>* out,
                std::vector<int>* index) {
  std::vector<QuadCam>& qc = *out;
  std::vector<int>& qc_index = *index;
  qc.clear();
  qc_index.clear();
  qc.reserve(scene.quads().size());
  for (std::size_t k = 0; k < scene.quads().size(); ++k) {
    const Quad& q = scene.quads()[k];
    QuadCam c;
    const Vec3 o = R * q.origin + t;
    c.n = R * q.normal;
    c.h = c.n.dot(o);
    if (!(c.h < -1e-9)) continue;
    c.u = R * q.u;
    c.v = R * q.v;
    // Bounding sphere against the field-of-view cone.
    const Vec3 centre = o + 0.5 * q.size_u * c.u + 0.5 * q.size_v * c.v;
    const double radius = 0.5 * std::hypot(q.size_u, q.size_v);
    const double dist = centre.norm();
    c.dmin = std::max(0.0, dist - radius);
    if (dist > radius) {
      const double ang = std::acos(std::clamp(centre.z() / dist, -1.0, 1.0));
      if (ang - std::asin(std::min(1.0, radius / dist)) > fov_angle + 1e-3) continue;
    }
    c.ou = o.dot(c.u);
    c.ov = o.dot(c.v);
    c.size_u = q.size_u;
    c.size_v = q.size_v;
    const Vec3 corners[4] = {o, o + q.size_u * c.u, o + q.size_u * c.u + q.size_v * c.v, o + q.size_v * c.v};
    for (int e = 0; e < 4; ++e) {
      Vec3 ne = corners[e].cross(corners[(e + 1) % 4]);
      const double len = ne.norm();
      if (len < 1e-12) {
        ne = Vec3::Zero();
      } else {
        ne /= len;
        if (ne.dot(corners[(e + 2) % 4]) < 0.0) ne = -ne;
      }
      c.edge[e] = ne;
    }
    qc.push_back(c);
    qc_index.push_back(static_cast<int>(k));
  }
}

}  // namespace

void EventCamera::render(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam,
                         const std::vector<char>& render_tile) {
  const SE3 T_cam_world = T_world_cam.inverse();
  const Mat3 R = T_cam_world.rotation_matrix();
  const Vec3 t = T_cam_world.translation();
  // Quads in the camera frame, culled by side and by the field of view.
  std::vector<QuadCam> qc;
  std::vector<int> qc_index;
  cull_quads(scene, R, t, std::acos(std::clamp(fov_cos_, -1.0, 1.0)), &qc, &qc_index);
  const Vec3 v_lin = twist_cam.head<3>();
  const Vec3 omega = twist_cam.tail<3>();
  const double v2 = v_lin.squaredNorm();
  const auto sky_log = static_cast<float>(std::log(scene.sky_intensity()));
  const bool has_hood = scene.options().hood_angle_rad > 0.0;
  const double tan_hood = std::tan(scene.options().hood_angle_rad);
  const auto hood_log = static_cast<float>(std::log(0.12));
  const auto& quads = scene.quads();
  std::vector<int> cand;
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) {
      const std::size_t ti = static_cast<std::size_t>(ty * tiles_x_ + tx);
      if (render_tile[ti] == 0) continue;
      // Candidates of this tile.
      cand.clear();
      const Vec3& a = tile_axis_[ti];
      const double sb = tile_sin_[ti];
      for (std::size_t k = 0; k < qc.size(); ++k) {
        bool outside = false;
        for (const Vec3& ne : qc[k].edge) {
          if (a.dot(ne) < -sb) {
            outside = true;
            break;
          }
        }
        if (!outside) cand.push_back(static_cast<int>(k));
      }
      // Nearest first: once a hit is closer than a quad's distance bound, no later quad can win.
      std::sort(cand.begin(), cand.end(), [&qc](int a1, int a2) {
        const double d1 = qc[static_cast<std::size_t>(a1)].dmin, d2 = qc[static_cast<std::size_t>(a2)].dmin;
        return d1 != d2 ? d1 < d2 : a1 < a2;
      });
      double max_rate = 0.0;
      const int x1 = std::min(width_, (tx + 1) * kTile), y1 = std::min(height_, (ty + 1) * kTile);
      for (int y = ty * kTile; y < y1; ++y) {
        for (int x = tx * kTile; x < x1; ++x) {
          const std::size_t i =
              static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
          const double dx = ray_x_[i], dy = ray_y_[i], dz = ray_z_[i];
          if (has_hood && dz > 0.0 && dy > (tan_hood + 0.15 * (dx / dz) * (dx / dz)) * dz) {
            L_new_[i] = hood_log;  // the vehicle's hood moves with the camera: constant, no motion
            continue;
          }
          double best = std::numeric_limits<double>::infinity();
          int bq = -1;
          double ba = 0.0, bb = 0.0, bcos = 1.0;
          for (const int ci : cand) {
            const QuadCam& q = qc[static_cast<std::size_t>(ci)];
            if (q.dmin >= best) break;
            const double denom = q.n.x() * dx + q.n.y() * dy + q.n.z() * dz;
            if (denom >= -1e-12) continue;
            const double lambda = q.h / denom;
            if (lambda >= best) continue;
            const double au = lambda * (q.u.x() * dx + q.u.y() * dy + q.u.z() * dz) - q.ou;
            if (au < 0.0 || au > q.size_u) continue;
            const double bv = lambda * (q.v.x() * dx + q.v.y() * dy + q.v.z() * dz) - q.ov;
            if (bv < 0.0 || bv > q.size_v) continue;
            best = lambda;
            bq = ci;
            ba = au;
            bb = bv;
            bcos = -denom;
          }
          const double alpha = alpha_[i];
          // |ω × d|
          const double cx = omega.y() * dz - omega.z() * dy;
          const double cy = omega.z() * dx - omega.x() * dz;
          const double cz = omega.x() * dy - omega.y() * dx;
          double rate = std::sqrt(cx * cx + cy * cy + cz * cz);
          if (bq < 0) {
            L_new_[i] = sky_log;
          } else {
            const Quad& quad = quads[static_cast<std::size_t>(qc_index[static_cast<std::size_t>(bq)])];
            const double w = 0.5 * alpha * best / std::max(bcos, 0.2);
            L_new_[i] = std::log(static_cast<float>(Scene::intensity(quad, ba, bb, w)));
            const double vd = v_lin.x() * dx + v_lin.y() * dy + v_lin.z() * dz;
            rate += std::sqrt(std::max(0.0, v2 - vd * vd)) / best;
          }
          rate /= alpha;
          if (rate > max_rate) max_rate = rate;
        }
      }
      tile_rate_[ti] = max_rate;
      pixel_renders_ += static_cast<std::uint64_t>((x1 - tx * kTile) * (y1 - ty * kTile));
    }
  }
}

double EventCamera::max_motion_px_per_s() const noexcept {
  double m = 0.0;
  for (double r : tile_rate_) m = std::max(m, r);
  return m;
}

void EventCamera::reset(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::int64_t t_us) {
  std::fill(tile_flag_.begin(), tile_flag_.end(), 1);
  render(scene, T_world_cam, twist_cam, tile_flag_);
  L_prev_ = L_new_;
  Rng rng = Rng::derive(seed_, "sim/events/initial_level", static_cast<std::uint64_t>(camera_index_));
  for (std::size_t i = 0; i < L_prev_.size(); ++i) {
    // Reference somewhere within (L - C-, L + C+): the first crossing happens at a random change.
    const double u = rng.uniform01();
    L_ref_[i] = static_cast<float>(L_prev_[i] + (u * (c_pos_[i] + c_neg_[i]) - c_neg_[i]) * 0.999);
  }
  std::fill(tile_t_last_.begin(), tile_t_last_.end(), t_us);
  t_prev_us_ = t_us;
  pending_.clear();
}

void EventCamera::emit_crossings(int tile, std::int64_t t0, std::int64_t t1) {
  const int tx = tile % tiles_x_, ty = tile / tiles_x_;
  const int x1 = std::min(width_, (tx + 1) * kTile), y1 = std::min(height_, (ty + 1) * kTile);
  const double span = static_cast<double>(t1 - t0);
  const std::int64_t refractory = options_.refractory_us;
  for (int y = ty * kTile; y < y1; ++y) {
    for (int x = tx * kTile; x < x1; ++x) {
      const std::size_t i =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      const float L0 = L_prev_[i];
      const float L1 = L_new_[i];
      L_prev_[i] = L1;
      const float ref = L_ref_[i];
      const float cp = c_pos_[i];
      const float cn = c_neg_[i];
      const bool up = L1 - ref >= cp;
      if (!up && !(ref - L1 >= cn)) continue;
      const double dL = static_cast<double>(L1) - static_cast<double>(L0);
      const double c = up ? cp : cn;
      const double sign = up ? 1.0 : -1.0;
      const int count = static_cast<int>(std::floor((up ? (L1 - ref) : (ref - L1)) / c));
      for (int k = 1; k <= count; ++k) {
        const double level = static_cast<double>(ref) + sign * k * c;
        double frac = std::abs(dL) > 1e-12 ? (level - static_cast<double>(L0)) / dL : 1.0;
        frac = std::clamp(frac, 0.0, 1.0);
        const std::int64_t t = t0 + static_cast<std::int64_t>(std::llround(frac * span));
        if (t - last_event_us_[i] >= refractory) {
          events_.push_back({t, static_cast<std::uint32_t>(i), static_cast<std::int8_t>(up ? 1 : -1)});
          last_event_us_[i] = t;
        }
      }
      L_ref_[i] = static_cast<float>(static_cast<double>(ref) + sign * count * c);
    }
  }
}

void EventCamera::step(const Scene& scene, const SE3& T_world_cam, const Vec6& twist_cam, std::int64_t t1_us,
                       std::int64_t next_dt_us, bool last, std::uint64_t step_index, EventChunk* out) {
  const std::int64_t t0 = t_prev_us_;
  const std::size_t num_tiles = tile_axis_.size();
  for (std::size_t ti = 0; ti < num_tiles; ++ti) {
    if (last) {
      tile_flag_[ti] = 1;
      continue;
    }
    const double rate = tile_rate_[ti] * 1.25;
    double allowed = rate > 1e-9 ? options_.max_motion_px / rate * 1e6 : static_cast<double>(options_.max_step_us);
    allowed = std::clamp(allowed, static_cast<double>(options_.min_step_us), static_cast<double>(options_.max_step_us));
    tile_flag_[ti] = static_cast<double>(t1_us + next_dt_us - tile_t_last_[ti]) > allowed ? 1 : 0;
  }
  render(scene, T_world_cam, twist_cam, tile_flag_);
  events_.clear();
  for (std::size_t ti = 0; ti < num_tiles; ++ti) {
    if (tile_flag_[ti] == 0) continue;
    emit_crossings(static_cast<int>(ti), tile_t_last_[ti], t1_us);
    tile_t_last_[ti] = t1_us;
  }
  // Background noise and hot pixels in (t0, t1], from a per-step substream.
  Rng rng = Rng::derive(seed_, "sim/events/noise", (static_cast<std::uint64_t>(camera_index_) << 40U) + step_index);
  const double dt_s = static_cast<double>(t1_us - t0) * 1e-6;
  const std::size_t n = L_new_.size();
  const auto span_u = static_cast<std::uint32_t>(std::max<std::int64_t>(1, t1_us - t0));
  const std::uint64_t num_noise = poisson(rng, options_.noise_rate_hz * static_cast<double>(n) * dt_s);
  for (std::uint64_t k = 0; k < num_noise; ++k) {
    const std::uint32_t idx = rng.uniform_index(static_cast<std::uint32_t>(n));
    const std::int64_t t = t0 + 1 + rng.uniform_index(span_u);
    events_.push_back({std::min(t, t1_us), idx, static_cast<std::int8_t>(rng.uniform01() < 0.5 ? 1 : -1)});
  }
  for (const std::uint32_t idx : hot_pixels_) {
    const std::uint64_t m = poisson(rng, options_.hot_pixel_rate_hz * dt_s);
    for (std::uint64_t k = 0; k < m; ++k) {
      const std::int64_t t = t0 + 1 + rng.uniform_index(span_u);
      events_.push_back({std::min(t, t1_us), idx, static_cast<std::int8_t>(rng.uniform01() < 0.7 ? 1 : -1)});
    }
  }
  const auto less = [](const RawEvent& a, const RawEvent& b) {
    if (a.t_us != b.t_us) return a.t_us < b.t_us;
    if (a.idx != b.idx) return a.idx < b.idx;
    return a.polarity < b.polarity;
  };
  std::sort(events_.begin(), events_.end(), less);
  merged_.clear();
  merged_.reserve(pending_.size() + events_.size());
  std::merge(pending_.begin(), pending_.end(), events_.begin(), events_.end(), std::back_inserter(merged_), less);
  // Release what no tile can precede any more: t < min over tiles of their last render.
  std::int64_t watermark = t1_us;
  for (std::int64_t tl : tile_t_last_) watermark = std::min(watermark, tl);
  std::size_t release = merged_.size();
  if (!last) {
    release = static_cast<std::size_t>(std::lower_bound(merged_.begin(), merged_.end(), watermark,
                                                        [](const RawEvent& e, std::int64_t w) { return e.t_us < w; }) -
                                       merged_.begin());
  }
  const auto w = static_cast<std::uint32_t>(width_);
  for (std::size_t k = 0; k < release; ++k) {
    const RawEvent& e = merged_[k];
    out->t_us.push_back(e.t_us);
    out->x.push_back(static_cast<std::uint16_t>(e.idx % w));
    out->y.push_back(static_cast<std::uint16_t>(e.idx / w));
    out->polarity.push_back(e.polarity);
  }
  pending_.assign(merged_.begin() + static_cast<std::ptrdiff_t>(release), merged_.end());
  t_prev_us_ = t1_us;
}

}  // namespace esvo::sim
