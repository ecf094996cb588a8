#include "esvo/frontend/temporal_matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "esvo/frontend/subpixel.hpp"
#include "subpixel_strided.hpp"
#include "zncc.hpp"

namespace esvo::frontend {

std::vector<PredictedFeature> predict_features(const std::vector<StereoFeature>& prev, const RectifiedStereoCamera& cam,
                                               const SE3* T_cur_prev) {
  std::vector<PredictedFeature> out(prev.size());
  for (std::size_t j = 0; j < prev.size(); ++j) {
    const StereoFeature& p = prev[j];
    PredictedFeature& o = out[j];
    if (T_cur_prev == nullptr) {
      o = {p.left, p.right, true};
      continue;
    }
    const double d = p.disparity_px();
    if (!(d > 0.0)) continue;
    const Vec3 X = cam.triangulate(p.left, d);
    const Vec3 Xc = *T_cur_prev * X;
    if (!(Xc.z() > 1e-6)) continue;
    o.left = p.left + (cam.project_left(Xc) - cam.project_left(X));
    o.right = p.right + (cam.project_right(Xc) - cam.project_right(X));
    o.valid = o.left.allFinite() && o.right.allFinite();
  }
  return out;
}

namespace {

// The first point c + s i (i integer) at or above lo.
int grid_start(int c, int lo, int s) noexcept {
  const int diff = lo - c;
  const int i = diff >= 0 ? (diff + s - 1) / s : -((-diff) / s);
  return c + s * i;
}

// Inclusive bounds of window centres.
struct WindowBounds {
  int u_lo = 0, u_hi = -1, v_lo = 0, v_hi = -1;
  [[nodiscard]] bool empty() const noexcept { return u_lo > u_hi || v_lo > v_hi; }
};

// The square of half-side r around (cu, cv), clipped to the centres whose window fits the image.
WindowBounds clipped_square(int cu, int cv, int r, const SensorSize& rs, int m) noexcept {
  return {std::max(cu - r, m), std::min(cu + r, rs.width_px - 1 - m), std::max(cv - r, m),
          std::min(cv + r, rs.height_px - 1 - m)};
}

// What search_window maximises, and how it refines the winner. Both policies have:
//   view(): the surface view the search reads;
//   scan(u_lo, u_hi, v_lo, v_hi, s, ...): the first strict maximum (row-major) over the centres
//     (u_lo + s i, v_lo + s j) within the bounds, updating (*best, *bu, *bv);
//   at(u, v): one window's score; zncc(best, u, v): the ZNCC of the winner (it must reach min_zncc);
//   lk(...): Lucas-Kanade from the winner.

// ZNCC with the descriptor: the pruned argmax of WindowScorer over the memo's window statistics.
class ZnccScore {
 public:
  ZnccScore(const Descriptor& desc, const SurfaceView& sv, DenseRowScratch* scratch)
      : desc_(desc), sv_(sv), scorer_(desc, sv), scratch_(scratch) {}
  void scan(int u_lo, int u_hi, int v_lo, int v_hi, int s, double* best, int* bu, int* bv) const {
    const int u_last = u_lo + s * ((u_hi - u_lo) / s);
    scratch_->dots.resize(static_cast<std::size_t>(u_last - u_lo + 1));
    float* dots = scratch_->dots.data();
    for (int v = v_lo; v <= v_hi; v += s) {
      scorer_.dots(v, u_lo, u_last, dots);
      if (s == 1) {
        scorer_.offer_row(dots, u_lo, u_last, v, /*descending=*/false, best, bu, bv);
      } else {
        scorer_.offer_row_grid(dots, u_lo, u_last, v, 0, s, /*descending=*/false, best, bu, bv);
      }
    }
  }
  [[nodiscard]] double at(int u, int v) const noexcept { return scorer_.score(u, v); }
  [[nodiscard]] double zncc(double best, int, int) const noexcept { return best; }
  bool lk(const float* block, int cols, int rows, int q0, int r0, const DenseWindowOptions& o,
          Vec2* shift) const noexcept {
    return refine_lk_strided(desc_, block, sv_.stride, cols, rows, q0, r0, /*two_d=*/true, shift, o.lk_max_iterations,
                             o.lk_min_step_px);
  }

 private:
  const Descriptor& desc_;
  const SurfaceView& sv_;
  WindowScorer scorer_;
  DenseRowScratch* scratch_;
};

// Least SSD to the previous raw patch (no gain or offset; see match_dense_window).
class SsdScore {
 public:
  SsdScore(const Descriptor& desc, const RawPatch& raw, const SurfaceView& sv) : desc_(desc), raw_(raw), sv_(sv) {}
  void scan(int u_lo, int u_hi, int v_lo, int v_hi, int s, double* best, int* bu, int* bv) const noexcept {
    for (int v = v_lo; v <= v_hi; v += s) {
      for (int u = u_lo; u <= u_hi; u += s) {
        const double score = at(u, v);
        if (score > *best) {
          *best = score;
          *bu = u;
          *bv = v;
        }
      }
    }
  }
  [[nodiscard]] double at(int u, int v) const noexcept {
    return window_neg_ssd(raw_, sv_.at(u - kPatchRadius, v - kPatchRadius), sv_.stride);
  }
  [[nodiscard]] double zncc(double, int u, int v) const noexcept {
    return window_score(desc_, sv_.at(u - kPatchRadius, v - kPatchRadius), sv_.stride);
  }
  bool lk(const float* block, int cols, int rows, int q0, int r0, const DenseWindowOptions& o,
          Vec2* shift) const noexcept {
    return refine_lk_raw_strided(raw_, block, sv_.stride, cols, rows, q0, r0, shift, o.lk_max_iterations,
                                 o.lk_min_step_px);
  }

 private:
  const Descriptor& desc_;
  const RawPatch& raw_;
  const SurfaceView& sv_;
};

// The exact argmax of `score` over the centres S, or (stride s > 1, approximate) over the grid of step
// s through (cu, cv) and then the full-resolution neighbourhood +-(s - 1) of its best (or, if S holds
// no grid point, of the clamped centre).
template <class Score>
void argmax(const Score& score, int cu, int cv, const WindowBounds& S, int stride, double* best, int* bu, int* bv) {
  if (stride <= 1) {
    score.scan(S.u_lo, S.u_hi, S.v_lo, S.v_hi, 1, best, bu, bv);
    return;
  }
  const int gu = grid_start(cu, S.u_lo, stride), gv = grid_start(cv, S.v_lo, stride);
  int cbu = std::clamp(cu, S.u_lo, S.u_hi), cbv = std::clamp(cv, S.v_lo, S.v_hi);
  if (gu <= S.u_hi && gv <= S.v_hi) score.scan(gu, S.u_hi, gv, S.v_hi, stride, best, &cbu, &cbv);
  *best = -std::numeric_limits<double>::infinity();
  const int nu_lo = std::max(S.u_lo, cbu - (stride - 1)), nu_hi = std::min(S.u_hi, cbu + (stride - 1));
  const int nv_lo = std::max(S.v_lo, cbv - (stride - 1)), nv_hi = std::min(S.v_hi, cbv + (stride - 1));
  score.scan(nu_lo, nu_hi, nv_lo, nv_hi, 1, best, bu, bv);
}

// The dense search of match_dense_window over the centres `S`, reading the surface through a view of
// the centres `V` (S within V; the sub-pixel step may read V beyond S). With `beyond` (a square that
// contains S): empty, before any sub-pixel step, also when the best lies on a side of S that `beyond`
// extends past.
template <class Score>
std::optional<Vec2> search_window(const Score& score, const SurfaceView& sv, const WindowBounds& S,
                                  const WindowBounds& V, int cu, int cv, const DenseWindowOptions& o,
                                  const WindowBounds* beyond, Descriptor* out_desc, RawPatch* out_raw) {
  double best = -std::numeric_limits<double>::infinity();
  int bu = 0, bv = 0;
  argmax(score, cu, cv, S, std::min(o.stride, std::max(o.radius_px, 1)), &best, &bu, &bv);
  if (!(score.zncc(best, bu, bv) >= o.min_zncc)) return std::nullopt;
  if (beyond != nullptr && !((bu > S.u_lo || S.u_lo == beyond->u_lo) && (bu < S.u_hi || S.u_hi == beyond->u_hi) &&
                             (bv > S.v_lo || S.v_lo == beyond->v_lo) && (bv < S.v_hi || S.v_hi == beyond->v_hi))) {
    return std::nullopt;
  }
  Vec2 pos(bu, bv);
  Vec2 shift;
  const int u0 = V.u_lo - kPatchRadius, v0 = V.v_lo - kPatchRadius;
  const int cols = (V.u_hi - V.u_lo) + kPatchSide, rows = (V.v_hi - V.v_lo) + kPatchSide;
  if (o.subpixel && o.method == SubpixelMethod::Lk &&
      score.lk(sv.at(u0, v0), cols, rows, bu - kPatchRadius - u0, bv - kPatchRadius - v0, o, &shift)) {
    pos += shift;
  } else if (o.subpixel) {
    if (bu > S.u_lo && bu < S.u_hi) pos.x() += parabola_offset(score.at(bu - 1, bv), best, score.at(bu + 1, bv));
    if (bv > S.v_lo && bv < S.v_hi) pos.y() += parabola_offset(score.at(bu, bv - 1), best, score.at(bu, bv + 1));
  }
  // The descriptor at the rounded refined position (the centre a caller derives from it).
  const int du = std::clamp(static_cast<int>(std::lround(pos.x())), V.u_lo, V.u_hi);
  const int dv = std::clamp(static_cast<int>(std::lround(pos.y())), V.v_lo, V.v_hi);
  if (out_desc != nullptr &&
      !window_descriptor(sv.at(du - kPatchRadius, dv - kPatchRadius), sv.stride, out_desc, out_raw)) {
    return std::nullopt;
  }
  return pos;
}

// search_window with the score of the options: SSD to `ssd_raw` if given (on the surface values),
// else ZNCC (on the memo's window statistics).
std::optional<Vec2> search(const Descriptor& desc, int cu, int cv, const WindowBounds& S, const WindowBounds& V,
                           const RectifiedTimeSurface& surface, const ArcStarDetector& maps, std::int64_t t_us,
                           const DenseWindowOptions& o, DenseRowScratch* scratch, Descriptor* out_desc,
                           const RawPatch* ssd_raw, RawPatch* out_raw, const WindowBounds* beyond = nullptr) {
  if (ssd_raw != nullptr) {
    const int u0 = V.u_lo - kPatchRadius, v0 = V.v_lo - kPatchRadius;
    const int cols = (V.u_hi - V.u_lo) + kPatchSide, rows = (V.v_hi - V.v_lo) + kPatchSide;
    const SurfaceView sv = surface.values(maps, t_us, u0, v0, u0 + cols - 1, v0 + rows - 1);
    return search_window(SsdScore(desc, *ssd_raw, sv), sv, S, V, cu, cv, o, beyond, out_desc, out_raw);
  }
  const SurfaceView sv = surface.windows(maps, t_us, V.u_lo, V.v_lo, V.u_hi, V.v_hi);
  return search_window(ZnccScore(desc, sv, scratch), sv, S, V, cu, cv, o, beyond, out_desc, out_raw);
}

}  // namespace

std::optional<Vec2> match_dense_window(const Descriptor& desc, const Vec2& center, const RectifiedTimeSurface& surface,
                                       const ArcStarDetector& maps, std::int64_t t_us, const DenseWindowOptions& o,
                                       DenseRowScratch* scratch, Descriptor* out_desc, const RawPatch* ssd_raw,
                                       RawPatch* out_raw) {
  if (!center.allFinite()) return std::nullopt;
  const SensorSize& rs = surface.rect_size();
  const int m = surface.margin();
  const double cu_d = std::round(center.x()), cv_d = std::round(center.y());
  if (cu_d < -1e6 || cu_d > 1e6 || cv_d < -1e6 || cv_d > 1e6) return std::nullopt;
  const int cu = static_cast<int>(cu_d), cv = static_cast<int>(cv_d);
  const WindowBounds full = clipped_square(cu, cv, o.radius_px, rs, m);
  if (full.empty()) return std::nullopt;
  if (o.near_radius_px > 0 && o.near_radius_px < o.radius_px) {
    // Near the prediction first. Its best stands unless it lies on a side of the near square that the
    // full square extends beyond (the peak may lie outside) or nothing reached min_zncc: then the
    // full square decides. The view reaches 2 px beyond the near square (within the full one), so
    // that LK has the samples it would read in the full one.
    const WindowBounds near = clipped_square(cu, cv, o.near_radius_px, rs, m);
    if (!near.empty()) {
      const WindowBounds view = clipped_square(cu, cv, std::min(o.near_radius_px + 2, o.radius_px), rs, m);
      std::optional<Vec2> pos =
          search(desc, cu, cv, near, view, surface, maps, t_us, o, scratch, out_desc, ssd_raw, out_raw, &full);
      if (pos) return pos;
    }
  }
  return search(desc, cu, cv, full, full, surface, maps, t_us, o, scratch, out_desc, ssd_raw, out_raw);
}

}  // namespace esvo::frontend
