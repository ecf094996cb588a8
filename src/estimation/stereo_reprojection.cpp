#include "esvo/estimation/stereo_reprojection.hpp"

#include <cmath>

namespace esvo::estimation {

std::optional<Vec3> triangulate_quad(const QuadMatch& quad, const RectifiedStereoCamera& camera,
                                     const TriangulationConfig& config) noexcept {
  if (!quad.prev_left.allFinite() || !quad.prev_right.allFinite() || !quad.cur_left.allFinite() ||
      !quad.cur_right.allFinite()) {
    return std::nullopt;
  }
  const double disparity_px = quad.prev_left.x() - quad.prev_right.x();
  if (!(disparity_px >= config.min_disparity_px)) return std::nullopt;
  const Vec3 X = camera.triangulate(quad.prev_left, disparity_px);
  if (!X.allFinite() || !(X.z() > 0.0)) return std::nullopt;
  return X;
}

void triangulate_quads(const std::vector<QuadMatch>& quads, const RectifiedStereoCamera& camera,
                       const TriangulationConfig& config, std::vector<StereoPoint>* out) {
  out->clear();
  out->reserve(quads.size());
  for (std::size_t i = 0; i < quads.size(); ++i) {
    const QuadMatch& q = quads[i];
    if (const auto X = triangulate_quad(q, camera, config)) {
      out->push_back({*X, Vec4(q.cur_left.x(), q.cur_left.y(), q.cur_right.x(), q.cur_right.y()),
                      Vec4(q.prev_left.x(), q.prev_left.y(), q.prev_right.x(), q.prev_right.y()),
                      static_cast<std::uint32_t>(i)});
    }
  }
}

}  // namespace esvo::estimation
