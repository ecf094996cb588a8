#pragma once
// Procedural scenes of textured planar rectangles ("quads"; a box is five of them), ray cast
// analytically (ray-plane intersection + texture lookup), and the street path the car follows.
//
// Textures: a base intensity plus random axis-aligned rectangles at three scales (cells of size c,
// c/3, c/9 in the quad's texture frame, which is rotated per quad); each cell holds at most one
// rectangle, derived by hashing (quad seed, level, cell index), so textures are infinite, need no
// storage and are the same on every machine. Anti-aliasing: the texture is integrated exactly over a
// square box footprint of the pixel (rectangle coverage is a product of 1-D interval overlaps), so
// edges fall between pixel centres and events are not tied to pixel-aligned edges.
//
// World frame: z up. Quads are one-sided: seen only from the side their normal points to.

#include <cstdint>
#include <vector>

#include "esvo/common/rng.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/sim/options.hpp"

namespace esvo::sim {

struct QuadTexture {
  std::uint64_t seed = 0;
  double base = 0.5;       // base intensity (0..1)
  double cell_m = 0.9;     // level-0 cell size
  double fill = 0.7;       // probability of a rectangle per cell
  double contrast = 0.35;  // max |intensity step|
  double angle_rad = 0.0;  // texture frame rotation in the quad plane
  double cos_angle = 1.0;  // cached by Scene (cos / sin of angle_rad)
  double sin_angle = 0.0;
  double offset_s = 0.0;  // texture frame offset
  double offset_t = 0.0;
  int levels = 3;  // 0: uniform (base only)
  // Test textures: half-plane (edge) or centred square; uniform base otherwise.
  enum class Pattern : std::uint8_t { Random, Edge, Square } pattern = Pattern::Random;
  double pattern_size = 0.0;   // square side / edge position (in quad coordinates)
  double pattern_value = 1.0;  // intensity of the bright part
};

struct Quad {
  Vec3 origin;  // corner (0, 0)
  Vec3 u, v;    // unit edge directions, u × v = normal
  Vec3 normal;  // visible side
  double size_u = 1.0, size_v = 1.0;
  double shade = 1.0;  // multiplies the texture (lighting by orientation)
  QuadTexture texture;
};

// The centre line of the street: heading ψ(s) smooth in arc length s, position integrated exactly
// enough (Gauss-Legendre on 1 m nodes); z = 0.
class StreetPath {
 public:
  StreetPath() = default;
  // Turns of random sign and angle (0.5-1.5 turn_angle_rad), radius uniform in [radius_min_m,
  // radius_min_m + radius_spread_m] (turn length at least 15 m), spaced 0.5-1.5 turn_spacing_m apart.
  StreetPath(double length_m, double turn_angle_rad, double turn_spacing_m, double radius_min_m, double radius_spread_m,
             std::uint64_t seed);
  [[nodiscard]] double length_m() const noexcept { return length_m_; }
  [[nodiscard]] double heading(double s) const noexcept;
  [[nodiscard]] Vec2 position(double s) const noexcept;

 private:
  struct Turn {
    double s0, length, angle;
  };
  std::vector<Turn> turns_;
  std::vector<Vec2> nodes_;  // position at s = k metres
  double length_m_ = 0.0;
};

class Scene {
 public:
  // Builds the scene of `options` from the "sim/scene" stream of `seed`.
  Scene(const SceneOptions& options, std::uint64_t seed);

  [[nodiscard]] const std::vector<Quad>& quads() const noexcept { return quads_; }
  [[nodiscard]] const StreetPath& street() const noexcept { return street_; }
  [[nodiscard]] double sky_intensity() const noexcept { return sky_; }
  [[nodiscard]] const SceneOptions& options() const noexcept { return options_; }

  // Texture intensity at quad coordinates (a, b) with box half-width w (same units), shade applied.
  [[nodiscard]] static double intensity(const Quad& q, double a, double b, double w) noexcept;

  // Nearest hit of the ray o + λ d (λ > 0, d unit) over all quads: λ or +inf (brute force; the
  // renderer uses a culled version). Returns the intensity through `intensity_out` (sky if no hit).
  [[nodiscard]] double cast(const Vec3& o, const Vec3& d, double footprint_rad, double* intensity_out) const;

 private:
  void build_room(Rng& rng);
  void build_street(Rng& rng);
  void build_test_plane();
  void add_quad(const Vec3& origin, const Vec3& u_dir, double size_u, const Vec3& v_dir, double size_v, QuadTexture tex,
                double shade);
  void add_box(const Vec3& min_corner, const Vec3& size, double yaw_rad, const QuadTexture& tex, Rng& rng);

  SceneOptions options_;
  std::vector<Quad> quads_;
  StreetPath street_;
  double sky_ = 0.9;
};

}  // namespace esvo::sim
