#include "esvo/frontend/stereo_matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "esvo/frontend/subpixel.hpp"
#include "subpixel_strided.hpp"
#include "zncc.hpp"

namespace esvo::frontend {

DisparityRange disparity_range(const RectifiedStereoCamera& cam, const StereoMatchConfig& config) noexcept {
  const double fb = cam.f * cam.baseline_m;
  return {fb / config.max_depth_m, fb / config.min_depth_m};
}

namespace {

// The search bounds and integer winner of a dense row match.
struct DenseRowSearch {
  int uc = 0, vc = 0, d_lo = 0, d_hi = 0, v_lo = 0, v_hi = 0, best_d = 0, best_v = 0;
};

// The sub-pixel disparity of an integer dense row match (search bounds and winner in `p`).
double dense_row_disparity(const Descriptor& desc, const DenseRowSearch& p, double best, const SurfaceView& sv,
                           const WindowScorer& scorer, const StereoMatchConfig& config) noexcept {
  const int uc = p.uc, d_lo = p.d_lo, d_hi = p.d_hi, best_d = p.best_d, best_v = p.best_v;
  const int u0 = uc - d_hi - kPatchRadius;
  const int v0 = p.v_lo - kPatchRadius;
  // The block of (smoothed) values covering every candidate window (LK's bounds).
  const int cols = (d_hi - d_lo) + kPatchSide;
  const int rows = (p.v_hi - p.v_lo) + kPatchSide;
  double d_sub = best_d;
  Vec2 shift;
  const float* block = sv.at(u0, v0);
  if (config.subpixel && config.subpixel_method == SubpixelMethod::Lk &&
      refine_lk_strided(desc, block, sv.stride, cols, rows, (uc - best_d - kPatchRadius) - u0,
                        (best_v - kPatchRadius) - v0, /*two_d=*/false, &shift, config.lk_max_iterations,
                        config.lk_min_step_px)) {
    d_sub = best_d - shift.x();  // the right window moved by +dx: disparity shrinks
  } else if (config.subpixel && best_d > d_lo && best_d < d_hi) {
    const double sm = scorer.score(uc - (best_d - 1), best_v), sp = scorer.score(uc - (best_d + 1), best_v);
    d_sub = best_d + parabola_offset(sm, best, sp);
  }
  return d_sub;
}

}  // namespace

std::optional<StereoFeature> match_dense_row(const FeaturePoint& left, std::uint32_t left_index,
                                             const RectifiedTimeSurface& right_surface,
                                             const ArcStarDetector& right_maps, std::int64_t t_us,
                                             const DisparityRange& range, const StereoMatchConfig& config,
                                             DenseRowScratch* scratch) {
  const SensorSize& rs = right_surface.rect_size();
  const int m = right_surface.margin();
  const int uc = left.uc, vc = left.vc;
  // Right centres uc - d must keep the descriptor window (margin m) inside the image.
  int d_lo = std::max(1, static_cast<int>(std::ceil(range.min_px)));
  int d_hi = static_cast<int>(std::floor(range.max_px));
  d_hi = std::min(d_hi, uc - m);
  d_lo = std::max(d_lo, uc - (rs.width_px - 1 - m));
  if (d_lo > d_hi) return std::nullopt;
  const int dv_max = static_cast<int>(std::floor(config.max_row_diff_px));
  const int v_lo = std::max(vc - dv_max, m);
  const int v_hi = std::min(vc + dv_max, rs.height_px - 1 - m);
  if (v_lo > v_hi) return std::nullopt;
  const SurfaceView sv = right_surface.windows(right_maps, t_us, uc - d_hi, v_lo, uc - d_lo, v_hi);
  const WindowScorer scorer(left.desc, sv);
  const int nd = d_hi - d_lo + 1;
  scratch->dots.resize(static_cast<std::size_t>(nd) * static_cast<std::size_t>(v_hi - v_lo + 1));
  // dots of row v: dots + (v - v_lo) * nd, [u - (uc - d_hi)]
  auto row_dots = [&](int v) { return scratch->dots.data() + static_cast<std::ptrdiff_t>(v - v_lo) * nd; };
  double best = -std::numeric_limits<double>::infinity();
  int best_u = 0, best_v = 0;
  const int step = std::max(1, config.search_stride);
  for (int v = v_lo; v <= v_hi; ++v) {
    float* dots = row_dots(v);
    scorer.dots(v, uc - d_hi, uc - d_lo, dots);
    // d ascending = u descending
    if (step == 1) scorer.offer_row(dots, uc - d_hi, uc - d_lo, v, /*descending=*/true, &best, &best_u, &best_v);
  }
  if (step > 1) {
    // Approximate: the disparities d_lo, d_lo + step, ... (every row, d ascending), then the
    // full-resolution neighbourhood +-(step - 1) of their best (every row) decides.
    int cbu = uc - d_lo, cbv = v_lo;
    // u = uc - d for d = d_lo + i step, i.e. the grid q = (d_hi - d_lo) % step + k step of the row.
    for (int v = v_lo; v <= v_hi; ++v) {
      scorer.offer_row_grid(row_dots(v), uc - d_hi, uc - d_lo, v, (d_hi - d_lo) % step, step, /*descending=*/true,
                            &best, &cbu, &cbv);
    }
    best = -std::numeric_limits<double>::infinity();
    const int cd = uc - cbu;
    const int fd_lo = std::max(d_lo, cd - (step - 1)), fd_hi = std::min(d_hi, cd + (step - 1));
    for (int v = v_lo; v <= v_hi; ++v) {
      scorer.offer_row(row_dots(v) + (d_hi - fd_hi), uc - fd_hi, uc - fd_lo, v, /*descending=*/true, &best, &best_u,
                       &best_v);
    }
  }
  if (!(best >= config.min_zncc)) return std::nullopt;
  const int best_d = uc - best_u;
  if (config.max_second_ratio < 1.0) {
    // Uniqueness: the best score more than 2 px away from the winner (every row), computed only here
    // (the scan above skips windows that cannot win): rejected if it reaches ratio * best.
    const double thr = config.max_second_ratio * best;
    if (thr > 0.0) {
      // Only whether some window reaches thr matters (the dot products of the scan, kept per row).
      for (int v = v_lo; v <= v_hi; ++v) {
        if (scorer.any_at_least(row_dots(v), uc - d_hi, uc - d_lo, v, thr, best_u - 2, best_u + 2)) {
          return std::nullopt;
        }
      }
    } else {
      double second = -std::numeric_limits<double>::infinity();
      for (int v = v_lo; v <= v_hi; ++v) {
        for (int d = d_lo; d <= d_hi; ++d) {
          if (std::abs(d - best_d) <= 2) continue;
          second = std::max(second, scorer.score(uc - d, v));
        }
      }
      if (second >= thr) return std::nullopt;
    }
  }
  const DenseRowSearch search{uc, vc, d_lo, d_hi, v_lo, v_hi, best_d, best_v};
  const double d_sub = dense_row_disparity(left.desc, search, best, sv, scorer, config);
  StereoFeature f;
  f.left = left.pos;
  f.right = Vec2(left.pos.x() - d_sub, left.pos.y() + (best_v - vc));
  f.desc_left = left.desc;
  f.left_index = left_index;
  f.score = best;
  f.raw_left = left.raw;
  if (!window_descriptor(sv.at(best_u - kPatchRadius, best_v - kPatchRadius), sv.stride, &f.desc_right, &f.raw_right)) {
    return std::nullopt;
  }
  return f;
}

std::optional<StereoFeature> match_corner_row(const FeaturePoint& left, std::uint32_t left_index,
                                              const std::vector<FeaturePoint>& right, const DisparityRange& range,
                                              const StereoMatchConfig& config) {
  double best = -std::numeric_limits<double>::infinity();
  const FeaturePoint* best_r = nullptr;
  for (const FeaturePoint& r : right) {
    if (std::abs(r.pos.y() - left.pos.y()) > config.max_row_diff_px) continue;
    const double d = left.pos.x() - r.pos.x();
    if (d < range.min_px || d > range.max_px || d <= 0.0) continue;
    const double s = descriptor_score(left.desc, r.desc);
    if (s > best) {
      best = s;
      best_r = &r;
    }
  }
  if (best_r == nullptr || !(best >= config.min_zncc)) return std::nullopt;
  StereoFeature f;
  f.left = left.pos;
  f.right = best_r->pos;
  f.desc_left = left.desc;
  f.desc_right = best_r->desc;
  f.raw_left = left.raw;
  f.raw_right = best_r->raw;
  f.left_index = left_index;
  f.score = best;
  return f;
}

}  // namespace esvo::frontend
