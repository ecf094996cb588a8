#include "esvo/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace esvo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

constexpr std::uint64_t mix64(std::uint64_t z) noexcept {
  z = (z ^ (z >> 30U)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27U)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31U);
}

// Length of [a0, a1] ∩ [b0, b1].
inline double overlap(double a0, double a1, double b0, double b1) noexcept {
  const double lo = a0 > b0 ? a0 : b0;
  const double hi = a1 < b1 ? a1 : b1;
  return hi > lo ? hi - lo : 0.0;
}

// C2 smooth step 0 -> 1 on [0, 1] and its integral from 0.
inline double smoother(double x) noexcept {
  if (x <= 0.0) return 0.0;
  if (x >= 1.0) return 1.0;
  return x * x * x * (x * (6.0 * x - 15.0) + 10.0);
}

// floor() without a libm call (the x86-64 baseline has no SSE4.1 round instruction).
inline std::int64_t ifloor(double x) noexcept {
  const auto i = static_cast<std::int64_t>(x);
  return static_cast<double>(i) > x ? i - 1 : i;
}

// Contribution of one texture level: at most one rectangle per cell, integrated over the box
// [a - w, a + w] x [b - w, b + w] (w <= cell / 2, so at most 2 x 2 cells).
inline double level_sum(std::uint64_t level_seed, double cell, double fill, double contrast, double a, double b,
                        double w, double inv_area) noexcept {
  const double inv = 1.0 / cell;
  const std::int64_t i0 = ifloor((a - w) * inv);
  const std::int64_t i1 = ifloor((a + w) * inv);
  const std::int64_t j0 = ifloor((b - w) * inv);
  const std::int64_t j1 = ifloor((b + w) * inv);
  double sum = 0.0;
  for (std::int64_t j = j0; j <= j1; ++j) {
    const std::uint64_t hj = mix64(level_seed ^ (static_cast<std::uint64_t>(j) * 0xd1342543de82ef95ULL));
    for (std::int64_t i = i0; i <= i1; ++i) {
      const std::uint64_t h = mix64(hj + static_cast<std::uint64_t>(i) * 0x9e3779b97f4a7c15ULL);
      const double occ = static_cast<double>(h & 0xffffU) * (1.0 / 65536.0);
      if (occ >= fill) continue;
      const double fw = 0.25 + 0.7 * static_cast<double>((h >> 16U) & 0x3ffU) * (1.0 / 1024.0);
      const double fh = 0.25 + 0.7 * static_cast<double>((h >> 26U) & 0x3ffU) * (1.0 / 1024.0);
      const double px = static_cast<double>((h >> 36U) & 0x3ffU) * (1.0 / 1024.0);
      const double py = static_cast<double>((h >> 46U) & 0x3ffU) * (1.0 / 1024.0);
      const double mag = 0.3 + 0.7 * static_cast<double>((h >> 56U) & 0x7fU) * (1.0 / 128.0);
      const double amp = ((h >> 63U) != 0U ? -mag : mag) * contrast;
      const double x0 = (static_cast<double>(i) + (1.0 - fw) * px) * cell;
      const double y0 = (static_cast<double>(j) + (1.0 - fh) * py) * cell;
      const double cov = overlap(a - w, a + w, x0, x0 + fw * cell) * overlap(b - w, b + w, y0, y0 + fh * cell);
      sum += amp * cov;
    }
  }
  return sum * inv_area;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
StreetPath::StreetPath(double length_m, double turn_angle_rad, double turn_spacing_m, double radius_min_m,
                       double radius_spread_m, std::uint64_t seed)
    : length_m_(length_m) {
  Rng rng = Rng::derive(seed, "sim/scene/street_path");
  double s = 0.5 * turn_spacing_m * (0.6 + 0.8 * rng.uniform01());
  while (s < length_m) {
    const double angle = (rng.uniform01() < 0.5 ? -1.0 : 1.0) * turn_angle_rad * (0.5 + rng.uniform01());
    const double len = std::max(15.0, std::abs(angle) * (radius_min_m + radius_spread_m * rng.uniform01()));
    turns_.push_back({s, len, angle});
    s += len + turn_spacing_m * (0.5 + rng.uniform01());
  }
  // Integrate (cos ψ, sin ψ) on 1 m nodes with 5-point Gauss-Legendre.
  static constexpr double kX[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                   0.9061798459386640};
  static constexpr double kW[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                                   0.2369268850561891};
  const auto n = static_cast<std::size_t>(std::ceil(length_m)) + 2;
  nodes_.resize(n);
  nodes_[0] = Vec2::Zero();
  for (std::size_t k = 1; k < n; ++k) {
    Vec2 acc = Vec2::Zero();
    for (int q = 0; q < 5; ++q) {
      const double sq = static_cast<double>(k) - 0.5 + 0.5 * kX[q];
      const double h = heading(sq);
      acc += 0.5 * kW[q] * Vec2(std::cos(h), std::sin(h));
    }
    nodes_[k] = nodes_[k - 1] + acc;
  }
}

double StreetPath::heading(double s) const noexcept {
  double h = 0.0;
  for (const Turn& t : turns_) {
    if (s <= t.s0) break;
    h += t.angle * smoother((s - t.s0) / t.length);
  }
  return h;
}

Vec2 StreetPath::position(double s) const noexcept {
  if (nodes_.empty()) return Vec2(s, 0.0);
  s = std::clamp(s, 0.0, static_cast<double>(nodes_.size() - 2));
  const auto k = static_cast<std::size_t>(std::floor(s));
  const double r = s - static_cast<double>(k);
  if (r <= 0.0) return nodes_[k];
  static constexpr double kX[5] = {-0.9061798459386640, -0.5384693101056831, 0.0, 0.5384693101056831,
                                   0.9061798459386640};
  static constexpr double kW[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889, 0.4786286704993665,
                                   0.2369268850561891};
  Vec2 acc = Vec2::Zero();
  for (int q = 0; q < 5; ++q) {
    const double sq = static_cast<double>(k) + 0.5 * r * (1.0 + kX[q]);
    const double h = heading(sq);
    acc += 0.5 * r * kW[q] * Vec2(std::cos(h), std::sin(h));
  }
  return nodes_[k] + acc;
}

// ---------------------------------------------------------------------------------------------
double Scene::intensity(const Quad& q, double a, double b, double w) noexcept {
  const QuadTexture& t = q.texture;
  w = std::max(w, 1e-6);
  double value = t.base;
  switch (t.pattern) {
    case QuadTexture::Pattern::Edge: {
      // bright for a >= pattern_size
      const double f = std::clamp((a + w - t.pattern_size) / (2.0 * w), 0.0, 1.0);
      value = t.base + (t.pattern_value - t.base) * f;
      break;
    }
    case QuadTexture::Pattern::Square: {
      const double ca = 0.5 * q.size_u, cb = 0.5 * q.size_v, h = 0.5 * t.pattern_size;
      const double cov = overlap(a - w, a + w, ca - h, ca + h) * overlap(b - w, b + w, cb - h, cb + h) / (4.0 * w * w);
      value = t.base + (t.pattern_value - t.base) * cov;
      break;
    }
    case QuadTexture::Pattern::Random: {
      const double ta = t.cos_angle * a - t.sin_angle * b + t.offset_s;
      const double tb = t.sin_angle * a + t.cos_angle * b + t.offset_t;
      double cell = t.cell_m;
      const double inv_area = 1.0 / (4.0 * w * w);
      for (int level = 0; level < t.levels; ++level) {
        if (w > 0.5 * cell) break;  // finer levels average to ~0 over the footprint
        value += level_sum(t.seed + static_cast<std::uint64_t>(level) * 0x632be59bd9b4e019ULL, cell, t.fill, t.contrast,
                           ta, tb, w, inv_area);
        cell *= (1.0 / 3.0);
      }
      break;
    }
  }
  return std::clamp(value, 0.02, 1.0) * q.shade;
}

double Scene::cast(const Vec3& o, const Vec3& d, double footprint_rad, double* intensity_out) const {
  double best = std::numeric_limits<double>::infinity();
  const Quad* hit = nullptr;
  double ba = 0.0, bb = 0.0, bcos = 1.0;
  for (const Quad& q : quads_) {
    const double denom = q.normal.dot(d);
    if (denom >= -1e-12) continue;
    const double h = q.normal.dot(q.origin - o);
    if (h >= 0.0) continue;
    const double lambda = h / denom;
    if (!(lambda > 0.0) || lambda >= best) continue;
    const Vec3 p = o + lambda * d - q.origin;
    const double a = p.dot(q.u), b = p.dot(q.v);
    if (a < 0.0 || b < 0.0 || a > q.size_u || b > q.size_v) continue;
    best = lambda;
    hit = &q;
    ba = a;
    bb = b;
    bcos = -denom;
  }
  if (intensity_out != nullptr) {
    *intensity_out = hit == nullptr ? sky_ : intensity(*hit, ba, bb, 0.5 * footprint_rad * best / std::max(bcos, 0.2));
  }
  return best;
}

// ---------------------------------------------------------------------------------------------
Scene::Scene(const SceneOptions& options, std::uint64_t seed) : options_(options) {
  Rng rng = Rng::derive(seed, "sim/scene");
  switch (options.kind) {
    case SceneKind::Room:
      build_room(rng);
      break;
    case SceneKind::Street:
      street_ = StreetPath(options.street_length_m, options.turn_angle_rad, options.turn_spacing_m,
                           options.turn_radius_min_m, options.turn_radius_spread_m, seed);
      build_street(rng);
      break;
    case SceneKind::Edge:
    case SceneKind::Square:
      build_test_plane();
      break;
  }
}

void Scene::add_quad(const Vec3& origin, const Vec3& u_dir, double size_u, const Vec3& v_dir, double size_v,
                     QuadTexture tex, double shade) {
  Quad q;
  q.origin = origin;
  q.u = u_dir.normalized();
  q.v = v_dir.normalized();
  q.normal = q.u.cross(q.v).normalized();
  q.size_u = size_u;
  q.size_v = size_v;
  q.shade = shade;
  q.texture = tex;
  q.texture.cos_angle = std::cos(tex.angle_rad);
  q.texture.sin_angle = std::sin(tex.angle_rad);
  quads_.push_back(q);
}

namespace {

QuadTexture random_texture(Rng& rng, const SceneOptions& o, double cell_scale, double base_lo, double base_hi) {
  QuadTexture t;
  t.seed = rng.next_u64();
  t.base = rng.uniform(base_lo, base_hi);
  t.cell_m = o.texture_cell_m * cell_scale * rng.uniform(0.7, 1.3);
  t.fill = o.texture_fill;
  t.contrast = o.texture_contrast;
  t.angle_rad = rng.uniform01() < 0.5 ? 0.0 : rng.uniform(-0.6, 0.6);
  t.offset_s = rng.uniform(0.0, 100.0);
  t.offset_t = rng.uniform(0.0, 100.0);
  return t;
}

// Lambert-like shading for a light from above-front: surfaces facing up are brighter.
double shade_for(const Vec3& n) { return 0.75 + 0.2 * n.z() + 0.05 * n.x(); }

}  // namespace

void Scene::add_box(const Vec3& c0, const Vec3& size, double yaw_rad, const QuadTexture& tex, Rng& rng) {
  const Vec3 ex(std::cos(yaw_rad), std::sin(yaw_rad), 0.0);
  const Vec3 ey(-std::sin(yaw_rad), std::cos(yaw_rad), 0.0);
  const Vec3 ez = Vec3::UnitZ();
  const double sx = size.x(), sy = size.y(), sz = size.z();
  auto face_tex = [&](void) {
    QuadTexture t = tex;
    t.seed = rng.next_u64();
    t.base = std::clamp(tex.base + rng.uniform(-0.08, 0.08), 0.1, 0.9);
    return t;
  };
  // Outward normals: u × v = n.
  const Vec3 p000 = c0;
  const Vec3 p100 = c0 + sx * ex, p010 = c0 + sy * ey, p001 = c0 + sz * ez;
  add_quad(p000, ex, sx, ez, sz, face_tex(), shade_for(-ey));            // -y face: ex × ez = -ey
  add_quad(p010 + sx * ex, -ex, sx, ez, sz, face_tex(), shade_for(ey));  // +y face: -ex × ez = ey
  add_quad(p100, ey, sy, ez, sz, face_tex(), shade_for(ex));             // +x face: ey × ez = ex
  add_quad(p010, -ey, sy, ez, sz, face_tex(), shade_for(-ex));           // -x face
  add_quad(p001, ex, sx, ey, sy, face_tex(), shade_for(ez));             // top: ex × ey = ez
}

void Scene::build_room(Rng& rng) {
  const double W = options_.room_width_m, L = options_.room_length_m, H = options_.room_height_m;
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY(), ez = Vec3::UnitZ();
  // Room centred at (0, 0), floor at z = 0; inward normals.
  const double x0 = -0.5 * W, y0 = -0.5 * L;
  add_quad({x0, y0, 0.0}, ex, W, ey, L, random_texture(rng, options_, 0.8, 0.3, 0.5), shade_for(ez));      // floor
  add_quad({x0, y0 + L, H}, ex, W, -ey, L, random_texture(rng, options_, 1.2, 0.5, 0.7), shade_for(-ez));  // ceiling
  add_quad({x0, y0, 0.0}, ez, H, ex, W, random_texture(rng, options_, 1.0, 0.35, 0.65),
           shade_for(ey));  // y = y0 wall, n = +y
  add_quad({x0 + W, y0 + L, 0.0}, ez, H, -ex, W, random_texture(rng, options_, 1.0, 0.35, 0.65), shade_for(-ey));
  add_quad({x0, y0 + L, 0.0}, ez, H, -ey, L, random_texture(rng, options_, 1.0, 0.35, 0.65),
           shade_for(ex));  // x = x0, n = +x
  add_quad({x0 + W, y0, 0.0}, ez, H, ey, L, random_texture(rng, options_, 1.0, 0.35, 0.65), shade_for(-ex));
  // Furniture-like boxes in the outer ring (the drone flies in the inner region).
  for (int i = 0; i < options_.num_boxes; ++i) {
    const Vec3 size(rng.uniform(0.4, 1.4), rng.uniform(0.4, 1.4), rng.uniform(0.4, 2.0));
    const int wall = static_cast<int>(rng.uniform_index(4));
    const double along = rng.uniform(0.1, 0.9);
    const double gap = rng.uniform(0.05, 0.5);
    Vec3 c;
    switch (wall) {
      case 0:
        c = {x0 + along * (W - size.x()), y0 + gap, 0.0};
        break;
      case 1:
        c = {x0 + along * (W - size.x()), y0 + L - gap - size.y(), 0.0};
        break;
      case 2:
        c = {x0 + gap, y0 + along * (L - size.y()), 0.0};
        break;
      default:
        c = {x0 + W - gap - size.x(), y0 + along * (L - size.y()), 0.0};
        break;
    }
    const double yaw = rng.uniform(-0.25, 0.25);
    add_box(c, size, yaw, random_texture(rng, options_, 0.5, 0.25, 0.75), rng);
  }
  sky_ = 0.5;
}

void Scene::build_street(Rng& rng) {
  const double len = options_.street_length_m;
  // Ground: one large quad over the path's bounding box (+ margin).
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  for (double s = 0.0; s <= len; s += 5.0) {
    const Vec2 p = street_.position(s);
    xmin = std::min(xmin, p.x());
    xmax = std::max(xmax, p.x());
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  }
  const double m = 150.0;
  const Vec3 ex = Vec3::UnitX(), ey = Vec3::UnitY(), ez = Vec3::UnitZ();
  QuadTexture ground = random_texture(rng, options_, 0.5, 0.25, 0.35);
  ground.fill = 0.3 * options_.texture_fill;
  ground.contrast = 0.6 * options_.texture_contrast;
  ground.angle_rad = 0.0;
  add_quad({xmin - m, ymin - m, 0.0}, ex, xmax - xmin + 2 * m, ey, ymax - ymin + 2 * m, ground, 1.0);
  // Dashed centre-line markings and occasional crossings.
  QuadTexture paint;
  paint.levels = 0;
  paint.base = 0.85;
  for (double s = 5.0; s + 3.0 < len; s += 9.0) {
    const Vec2 p = street_.position(s);
    const double h = street_.heading(s + 1.5);
    const Vec3 t(std::cos(h), std::sin(h), 0.0), n(-std::sin(h), std::cos(h), 0.0);
    add_quad(Vec3(p.x(), p.y(), 0.01) - 0.075 * n, t, 3.0, n, 0.15, paint, 1.0);
  }
  // Facades on both sides: buildings of random length, setback and height, with gaps; their side
  // walls (returns) at the ends.
  for (int side = -1; side <= 1; side += 2) {
    double s = 0.0;
    while (s < len) {
      if (rng.uniform01() < options_.gap_probability) {
        s += rng.uniform(4.0, 15.0);
        continue;
      }
      const double blen = rng.uniform(8.0, 30.0);
      const double setback = options_.street_half_width_m + rng.uniform(0.0, options_.setback_spread_m);
      const double height = rng.uniform(6.0, 25.0);
      const double s1 = std::min(s + blen, len);
      const Vec2 pa = street_.position(s), pb = street_.position(s1);
      const double ha = street_.heading(s), hb = street_.heading(s1);
      const Vec2 na(-std::sin(ha), std::cos(ha)), nb(-std::sin(hb), std::cos(hb));
      // side = +1: left of the path (normal +n), facade faces -n (towards the street).
      const Vec2 a = pa + side * setback * na, b = pb + side * setback * nb;
      const Vec3 A(a.x(), a.y(), 0.0), B(b.x(), b.y(), 0.0);
      const double flen = (B - A).norm();
      if (flen > 1.0) {
        QuadTexture tex = random_texture(rng, options_, 3.0, 0.3, 0.7);
        tex.angle_rad = 0.0;
        // u along the facade, v up; u × v must point to the street.
        const Vec3 dir = (B - A) / flen;
        const Vec3 n_expected = side > 0 ? Vec3(-(B - A).y(), (B - A).x(), 0.0).normalized() * -1.0
                                         : Vec3(-(B - A).y(), (B - A).x(), 0.0).normalized();
        if (dir.cross(ez).dot(n_expected) > 0.0) {
          add_quad(A, dir, flen, ez, height, tex, 0.9);
        } else {
          add_quad(B, -dir, flen, ez, height, tex, 0.9);
        }
        // Returns: walls going back from the facade ends, perpendicular to it.
        const double depth = rng.uniform(6.0, 15.0);
        const Vec3 back = -n_expected;  // away from the street
        QuadTexture rtex = random_texture(rng, options_, 3.0, 0.25, 0.6);
        rtex.angle_rad = 0.0;
        // Return at A faces -dir, at B faces +dir.
        for (int end = 0; end < 2; ++end) {
          const Vec3 P = end == 0 ? A : B;
          const Vec3 n_ret = end == 0 ? -dir : dir;
          if (back.cross(ez).dot(n_ret) > 0.0) {
            add_quad(P, back, depth, ez, height, rtex, 0.8);
          } else {
            add_quad(P + depth * back, -back, depth, ez, height, rtex, 0.8);
          }
        }
      }
      s = s1;
    }
  }
  sky_ = 0.95;
}

void Scene::build_test_plane() {
  // Fronto-parallel plane z = plane_depth_m in the start camera frame (camera x right, y down, z
  // forward), normal -z (towards the camera): u = +x, v = -y gives u × v = -z.
  const double d = options_.plane_depth_m;
  const double half = 50.0 * d;
  QuadTexture tex;
  tex.levels = 0;
  tex.base = options_.dark_intensity;
  tex.pattern_value = options_.bright_intensity;
  if (options_.kind == SceneKind::Edge) {
    tex.pattern = QuadTexture::Pattern::Edge;
    tex.pattern_size = half + options_.edge_offset_m;  // quad coordinate a = x + half
  } else {
    tex.pattern = QuadTexture::Pattern::Square;
    tex.pattern_size = options_.square_size_m;
  }
  add_quad(Vec3(-half, half, d), Vec3::UnitX(), 2.0 * half, -Vec3::UnitY(), 2.0 * half, tex, 1.0);
  sky_ = options_.dark_intensity;
}

}  // namespace esvo::sim
