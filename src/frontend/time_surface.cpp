#include "esvo/frontend/time_surface.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/check.hpp"
#include "surface_rows.hpp"

namespace esvo::frontend {
namespace {

// Patches whose standard deviation is below this are flat: no reliable match (tau lies in [0, 1]).
constexpr double kFlatNorm = 1e-4;

// Bilinear interpolation of the four values of a cell at (fx, fy) in [0, 1)².
inline float bilerp(float t00, float t10, float t01, float t11, float fx, float fy) noexcept {
  const float top = t00 + fx * (t10 - t00);
  const float bottom = t01 + fx * (t11 - t01);
  return top + fy * (bottom - top);
}

}  // namespace

double zncc(const float* a, const float* b, int n) noexcept {
  if (n <= 0) return 0.0;
  double ma = 0.0, mb = 0.0;
  for (int i = 0; i < n; ++i) {
    ma += a[i];
    mb += b[i];
  }
  ma /= n;
  mb /= n;
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (int i = 0; i < n; ++i) {
    const double da = a[i] - ma;
    const double db = b[i] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  const double flat = kFlatNorm * kFlatNorm * n;
  if (saa <= flat || sbb <= flat) return 0.0;
  return std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
}

bool normalize_patch(const float* in, int n, float* out) noexcept {
  if (n <= 0) return false;
  double mean = 0.0;
  for (int i = 0; i < n; ++i) mean += in[i];
  mean /= n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) ss += (in[i] - mean) * (in[i] - mean);
  if (ss <= kFlatNorm * kFlatNorm * n) return false;
  const double inv = 1.0 / std::sqrt(ss);
  for (int i = 0; i < n; ++i) out[i] = static_cast<float>((in[i] - mean) * inv);
  return true;
}

void box3(const float* in, int cols, int rows, float* out) noexcept {
  const int oc = cols - 2;
  for (int r = 0; r + 2 < rows; ++r) {
    const float* a = in + static_cast<std::ptrdiff_t>(r) * cols;
    const float* b = a + cols;
    const float* c = b + cols;
    for (int q = 0; q < oc; ++q) {
      const float s = a[q] + a[q + 1] + a[q + 2] + b[q] + b[q + 1] + b[q + 2] + c[q] + c[q + 1] + c[q + 2];
      out[static_cast<std::ptrdiff_t>(r) * oc + q] = s * (1.0F / 9.0F);
    }
  }
}

namespace detail {

float tau_of_age(std::int64_t dt, bool valid, double inv_decay, const float* table) noexcept {
  constexpr double kLimit = static_cast<double>(kExpRange) * kExpSteps;
  const double x = static_cast<double>(dt) * inv_decay * kExpSteps;
  const double xc = std::min(x, kLimit);  // table index <= kLimit (the table has kLimit + 2 entries)
  const int k = static_cast<int>(xc);     // = the size_t conversion of tau_raw(), without its branches
  const float frac = static_cast<float>(xc - static_cast<double>(k));
  const auto i = static_cast<std::size_t>(k);
  const float value = table[i] + frac * (table[i + 1] - table[i]);
  // value * 1 = value, value * 0 = +0 (what tau_raw() returns): a select the compiler keeps branch-free
  return value * static_cast<float>(valid & (x < kLimit));
}

void raw_tau_row_scalar(const std::int64_t* t_last, std::size_t n, std::int64_t t_us, double inv_decay,
                        const float* table, float* out) noexcept {
  for (std::size_t k = 0; k < n; ++k) {
    const std::int64_t tl = std::max(t_last[2 * k], t_last[2 * k + 1]);
    out[k] = tau_of_age(std::max<std::int64_t>(t_us - tl, 0), true, inv_decay, table);
  }
}

void nearest_row_scalar(const std::int32_t* index, int n, const float* tau, float* dst) noexcept {
  for (int q = 0; q < n; ++q) dst[q] = index[q] >= 0 ? tau[index[q]] : 0.0F;
}

void plan_bilerp_blocks(const std::int32_t* cell, int n, std::int32_t rw, std::size_t tau_size,
                        BilerpBlock* out) noexcept {
  for (int i = 0; (i + 1) * kBilerpBlock <= n; ++i) {
    const std::int32_t* c = cell + static_cast<std::ptrdiff_t>(i) * kBilerpBlock;
    BilerpBlock& blk = out[i];
    blk = BilerpBlock{};
    if (rw <= 0 || *std::min_element(c, c + kBilerpBlock) < 0) continue;
    int x0 = c[0] % rw, x1 = x0, y0 = c[0] / rw, y1 = y0;
    for (int k = 1; k < kBilerpBlock; ++k) {
      x0 = std::min(x0, c[k] % rw);
      x1 = std::max(x1, c[k] % rw);
      y0 = std::min(y0, c[k] / rw);
      y1 = std::max(y1, c[k] / rw);
    }
    const int rows = y1 - y0 + 1;
    const std::size_t base = static_cast<std::size_t>(y0) * static_cast<std::size_t>(rw) + static_cast<std::size_t>(x0);
    if (x1 - x0 > kBilerpRun - 2 || rows > kBilerpMaxRows ||
        base + static_cast<std::size_t>(rows) * static_cast<std::size_t>(rw) + kBilerpRun > tau_size) {
      continue;
    }
    blk.base = static_cast<std::int32_t>(base);
    blk.rows = static_cast<std::uint8_t>(rows);
    for (int k = 0; k < kBilerpBlock; ++k) {
      for (int r = 1; r < rows; ++r) {
        if (c[k] / rw >= y0 + r) blk.below[r - 1] = static_cast<std::uint16_t>(blk.below[r - 1] | (1U << k));
      }
    }
  }
}

void bilerp_row_scalar(const std::int32_t* cell, const float* fx, const float* fy, int n, const float* tau,
                       std::int32_t rw, float* dst) noexcept {
  const auto w = static_cast<std::size_t>(rw);
  for (int q = 0; q < n; ++q) {
    const std::int32_t c = cell[q];
    if (c < 0) {
      dst[q] = 0.0F;
      continue;
    }
    const float* p = tau + c;
    dst[q] = bilerp(p[0], p[1], p[w], p[w + 1], fx[q], fy[q]);
  }
}

}  // namespace detail

RectifiedTimeSurface::RectifiedTimeSurface(const RectificationLut& lut, SensorSize raw_size,
                                           const TimeSurfaceConfig& config)
    : rect_size_(lut.rect_size()),
      inv_decay_(1.0 / static_cast<double>(config.decay_us)),
      smooth_(config.smoothing == DescriptorSmoothing::Box3) {
  bilinear_ = config.sampling == TimeSurfaceSampling::Bilinear;
  raw_width_ = raw_size.width_px;
  ESVO_CHECK(lut.raw_size() == raw_size) << "rectification table for " << lut.raw_size().width_px << "x"
                                         << lut.raw_size().height_px << ", maps " << raw_size.width_px << "x"
                                         << raw_size.height_px;
  ESVO_CHECK(config.decay_us > 0) << "decay " << config.decay_us;
  exp_table_.resize(detail::kExpTableSize);
  for (std::size_t k = 0; k < exp_table_.size(); ++k) {
    exp_table_[k] = static_cast<float>(std::exp(-static_cast<double>(k) / kExpSteps));
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  cache_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0F);
  stamp_.assign(cache_.size(), 0U);
  tiles_x_ = (w + kTileW - 1) / kTileW;
  tiles_y_ = (h + kTileH - 1) / kTileH;
  const std::size_t tiles = static_cast<std::size_t>(tiles_x_) * static_cast<std::size_t>(tiles_y_);
  if (smooth_) tau_.assign(cache_.size(), 0.0F);
  value_.assign(cache_.size(), 0.0F);
  mean_.assign(cache_.size(), 0.0);
  ss_.assign(cache_.size(), 0.0);
  hsum_.assign(static_cast<std::size_t>(kTileH + 4) * kTileW, 0.0);
  hsq_.assign(hsum_.size(), 0.0);
  tau_stamp_.assign(tiles, 0U);
  value_stamp_.assign(tiles, 0U);
  window_stamp_.assign(tiles, 0U);
  raw_index_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), -1);
  if (bilinear_) {
    cell_index_.assign(raw_index_.size(), -1);
    cell_fx_.assign(raw_index_.size(), 0.0F);
    cell_fy_.assign(raw_index_.size(), 0.0F);
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const float rx = lut.rect_to_raw_x(u, v);
      const float ry = lut.rect_to_raw_y(u, v);
      if (!std::isfinite(rx) || !std::isfinite(ry)) continue;
      if (bilinear_) {
        const double fx = std::floor(rx), fy = std::floor(ry);
        if (fx >= 0 && fy >= 0 && fx + 1 < raw_size.width_px && fy + 1 < raw_size.height_px) {
          const std::size_t j = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
          cell_index_[j] = static_cast<std::int32_t>(fy * raw_size.width_px + fx);
          cell_fx_[j] = static_cast<float>(rx - fx);
          cell_fy_[j] = static_cast<float>(ry - fy);
        }
      }
      const long x = std::lround(rx);
      const long y = std::lround(ry);
      if (x < 0 || y < 0 || x >= raw_size.width_px || y >= raw_size.height_px) continue;
      raw_index_[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)] =
          static_cast<std::int32_t>(y * raw_size.width_px + x);
    }
  }
  // Raw rows read by each row of tiles (bilinear cells: rows r and r + 1), so that ensure_tau computes
  // the raw tau of those rows once per raw pixel (instead of once per rectified pixel, four times
  // for bilinear sampling) in long sequential runs, then reads it by rectified pixel.
  const std::vector<std::int32_t>& sample = bilinear_ ? cell_index_ : raw_index_;
  const int below = bilinear_ ? 1 : 0;
  cell_rows_.assign(static_cast<std::size_t>(tiles_y_), {raw_size.height_px, -1});
  for (int ty = 0; ty < tiles_y_; ++ty) {
    auto& [lo, hi] = cell_rows_[static_cast<std::size_t>(ty)];
    for (int v = ty * kTileH; v < std::min(h, (ty + 1) * kTileH); ++v) {
      for (int u = 0; u < w; ++u) {
        const std::int32_t c =
            sample[static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u)];
        if (c < 0) continue;
        lo = std::min(lo, c / raw_width_);
        hi = std::max(hi, c / raw_width_ + below);
      }
    }
  }
  // The raw tau of the whole raw image, computed row by row when first needed in a frame (rows
  // of tiles share raw rows), padded so that the blocks at the image's end can read their runs too.
  raw_tau_.assign(
      static_cast<std::size_t>(raw_size.height_px) * static_cast<std::size_t>(raw_width_) + detail::kBilerpRun, 0.0F);
  raw_row_stamp_.assign(static_cast<std::size_t>(raw_size.height_px), 0U);
  blocks_per_row_ = w / detail::kBilerpBlock;
  cell_blocks_.assign(static_cast<std::size_t>(h) * static_cast<std::size_t>(blocks_per_row_), {});
  for (int v = 0; v < h; ++v) {
    detail::plan_bilerp_blocks(sample.data() + static_cast<std::ptrdiff_t>(v) * w, w, raw_width_, raw_tau_.size(),
                               cell_blocks_.data() + static_cast<std::ptrdiff_t>(v) * blocks_per_row_);
  }
}

float RectifiedTimeSurface::tau_raw(const ArcStarDetector& maps, std::int64_t t_us, std::size_t pixel) const noexcept {
  const std::int64_t tl = maps.t_latest(pixel);
  const std::int64_t dt = t_us > tl ? t_us - tl : 0;
  // exp(-x) from the table with linear interpolation (|error| < 2e-6); 0 beyond kExpRange.
  const double x = static_cast<double>(dt) * inv_decay_ * kExpSteps;
  if (!(x < kExpRange * kExpSteps)) return 0.0F;
  const auto k = static_cast<std::size_t>(x);
  const float frac = static_cast<float>(x - static_cast<double>(k));
  return exp_table_[k] + frac * (exp_table_[k + 1] - exp_table_[k]);
}

float RectifiedTimeSurface::tau(const ArcStarDetector& maps, std::int64_t t_us, std::size_t j) const noexcept {
  if (bilinear_) {
    const std::int32_t c = cell_index_[j];
    if (c < 0) return 0.0F;
    const auto p = static_cast<std::size_t>(c);
    const auto rw = static_cast<std::size_t>(raw_width_);
    const float fx = cell_fx_[j], fy = cell_fy_[j];
    return bilerp(tau_raw(maps, t_us, p), tau_raw(maps, t_us, p + 1), tau_raw(maps, t_us, p + rw),
                  tau_raw(maps, t_us, p + rw + 1), fx, fy);
  }
  const std::int32_t i = raw_index_[j];
  return i >= 0 ? tau_raw(maps, t_us, static_cast<std::size_t>(i)) : 0.0F;
}

void RectifiedTimeSurface::begin_frame(const ArcStarDetector& maps, std::int64_t t_us) const {
  if (frame_maps_ == &maps && frame_generation_ == maps.generation() && frame_t_ == t_us && frame_ != 0) return;
  frame_maps_ = &maps;
  frame_generation_ = maps.generation();
  frame_t_ = t_us;
  if (++frame_ == 0) {  // wrapped: forget every stamp
    std::fill(tau_stamp_.begin(), tau_stamp_.end(), 0U);
    std::fill(value_stamp_.begin(), value_stamp_.end(), 0U);
    std::fill(window_stamp_.begin(), window_stamp_.end(), 0U);
    std::fill(raw_row_stamp_.begin(), raw_row_stamp_.end(), 0U);
    frame_ = 1;
  }
}

// tau of the tile's pixels (the unsmoothed layer; with smoothing off it is the value layer itself).
void RectifiedTimeSurface::ensure_tau(int tx, int ty) const {
  const std::size_t tile =
      static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (tau_stamp_[tile] == frame_) return;
  tau_stamp_[tile] = frame_;
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_end = std::min(w, (tx + 1) * kTileW), v_end = std::min(h, (ty + 1) * kTileH);
  float* dst = smooth_ ? tau_.data() : value_.data();
  const ArcStarDetector& maps = *frame_maps_;
  const std::int64_t t_us = frame_t_;
  // tau of the raw rows under this row of tiles, once per raw pixel; then tau()'s sampling of them.
  const auto [lo, hi] = cell_rows_[static_cast<std::size_t>(ty)];
  if (lo > hi) {
    for (int v = ty * kTileH; v < v_end; ++v) {
      std::fill(dst + static_cast<std::ptrdiff_t>(v) * w + tx * kTileW,
                dst + static_cast<std::ptrdiff_t>(v) * w + u_end, 0.0F);
    }
    return;
  }
  const auto rw = static_cast<std::size_t>(raw_width_);
  for (int r = lo; r <= hi;) {
    if (raw_row_stamp_[static_cast<std::size_t>(r)] == frame_) {
      ++r;
      continue;
    }
    int r_end = r;  // the run of rows [r, r_end] not yet computed in this frame
    while (r_end + 1 <= hi && raw_row_stamp_[static_cast<std::size_t>(r_end + 1)] != frame_) ++r_end;
    for (int q = r; q <= r_end; ++q) raw_row_stamp_[static_cast<std::size_t>(q)] = frame_;
    const std::size_t first = static_cast<std::size_t>(r) * rw;
    const std::size_t n = static_cast<std::size_t>(r_end - r + 1) * rw;
    detail::raw_tau_row(maps.t_last_data() + 2 * first, n, t_us, inv_decay_, exp_table_.data(),
                        raw_tau_.data() + first);
    r = r_end + 1;
  }
  const int u0 = tx * kTileW;  // a multiple of kBilerpBlock: the tile's blocks are the row's
  for (int v = ty * kTileH; v < v_end; ++v) {
    const std::size_t j0 = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
    const detail::BilerpBlock* blocks =
        cell_blocks_.data() + static_cast<std::ptrdiff_t>(v) * blocks_per_row_ + u0 / detail::kBilerpBlock;
    if (bilinear_) {
      detail::bilerp_row(cell_index_.data() + j0, blocks, cell_fx_.data() + j0, cell_fy_.data() + j0, u_end - u0,
                         raw_tau_.data(), static_cast<std::int32_t>(rw), dst + j0);
    } else {
      detail::nearest_row(raw_index_.data() + j0, blocks, u_end - u0, raw_tau_.data(), static_cast<std::int32_t>(rw),
                          dst + j0);
    }
  }
}

// Values of the tile: box3 of tau (the 3x3 sum in box3's order, times 1/9) where the 3x3 lies inside
// the image (0 on the image border, which no descriptor reads), else tau itself.
void RectifiedTimeSurface::ensure_values(int tx, int ty) const {
  const std::size_t tile =
      static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (value_stamp_[tile] == frame_) return;
  value_stamp_[tile] = frame_;
  if (!smooth_) {
    ensure_tau(tx, ty);
    return;
  }
  for (int y = std::max(0, ty - 1); y <= std::min(tiles_y_ - 1, ty + 1); ++y) {
    for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) ensure_tau(x, y);
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_beg = std::max(1, tx * kTileW), u_end = std::min(w - 1, (tx + 1) * kTileW);
  const int v_beg = std::max(1, ty * kTileH), v_end = std::min(h - 1, (ty + 1) * kTileH);
  detail::box3_rows(tau_.data(), w, u_beg, u_end, v_beg, v_end, value_.data());
}

// Window statistics of the tile's centres (those whose 5x5 window lies inside the image): the mean
// and the sum of squared deviations sum(x^2) - sum(x) * mean.
void RectifiedTimeSurface::ensure_windows(int tx, int ty) const {
  const std::size_t tile =
      static_cast<std::size_t>(ty) * static_cast<std::size_t>(tiles_x_) + static_cast<std::size_t>(tx);
  if (window_stamp_[tile] == frame_) return;
  window_stamp_[tile] = frame_;
  for (int y = std::max(0, ty - 1); y <= std::min(tiles_y_ - 1, ty + 1); ++y) {
    for (int x = std::max(0, tx - 1); x <= std::min(tiles_x_ - 1, tx + 1); ++x) ensure_values(x, y);
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  const int u_beg = std::max(kPatchRadius, tx * kTileW), u_end = std::min(w - kPatchRadius, (tx + 1) * kTileW);
  const int v_beg = std::max(kPatchRadius, ty * kTileH), v_end = std::min(h - kPatchRadius, (ty + 1) * kTileH);
  if (u_beg >= u_end || v_beg >= v_end) return;
  static_assert(kTileW == detail::kRowSumStride);
  detail::window_stats(value_.data(), w, u_beg, u_end, v_beg, v_end, hsum_.data(), hsq_.data(), mean_.data(),
                       ss_.data());
}

SurfaceView RectifiedTimeSurface::values(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                         int v_hi) const {
  begin_frame(maps, t_us);
  for (int ty = v_lo / kTileH; ty <= v_hi / kTileH; ++ty) {
    for (int tx = u_lo / kTileW; tx <= u_hi / kTileW; ++tx) ensure_values(tx, ty);
  }
  return view();
}

SurfaceView RectifiedTimeSurface::windows(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                          int v_hi) const {
  begin_frame(maps, t_us);
  for (int ty = v_lo / kTileH; ty <= v_hi / kTileH; ++ty) {
    for (int tx = u_lo / kTileW; tx <= u_hi / kTileW; ++tx) ensure_windows(tx, ty);
  }
  return view();
}

void RectifiedTimeSurface::prepare_frame(const ArcStarDetector& maps, std::int64_t t_us) const {
  begin_frame(maps, t_us);
  for (int ty = 0; ty < tiles_y_; ++ty) {
    for (int tx = 0; tx < tiles_x_; ++tx) ensure_windows(tx, ty);
  }
}

void RectifiedTimeSurface::sample(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols, int rows,
                                  float* out) const noexcept {
  if (cache_maps_ != &maps || cache_generation_ != maps.generation() || cache_t_ != t_us || stamp_now_ == 0) {
    cache_maps_ = &maps;
    cache_generation_ = maps.generation();
    cache_t_ = t_us;
    if (++stamp_now_ == 0) {  // wrapped: forget every stamp
      std::fill(stamp_.begin(), stamp_.end(), 0U);
      stamp_now_ = 1;
    }
  }
  const int w = rect_size_.width_px;
  for (int r = 0; r < rows; ++r) {
    const std::size_t base =
        static_cast<std::size_t>(v0 + r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
    float* o = out + static_cast<std::ptrdiff_t>(r) * cols;
    for (int q = 0; q < cols; ++q) {
      const std::size_t j = base + static_cast<std::size_t>(q);
      if (stamp_[j] == stamp_now_) {
        o[q] = cache_[j];
        continue;
      }
      const float value = tau(maps, t_us, j);
      cache_[j] = value;
      stamp_[j] = stamp_now_;
      o[q] = value;
    }
  }
}

void RectifiedTimeSurface::block(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols, int rows,
                                 std::vector<float>* scratch, std::vector<float>* out) const {
  out->resize(static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows));
  if (!smooth_) {
    sample(maps, t_us, u0, v0, cols, rows, out->data());
    return;
  }
  scratch->resize(static_cast<std::size_t>(cols + 2) * static_cast<std::size_t>(rows + 2));
  sample(maps, t_us, u0 - 1, v0 - 1, cols + 2, rows + 2, scratch->data());
  box3(scratch->data(), cols + 2, rows + 2, out->data());
}

bool RectifiedTimeSurface::descriptor(const ArcStarDetector& maps, std::int64_t t_us, int uc, int vc, Descriptor* out,
                                      RawPatch* raw_out) const {
  const int m = margin();
  if (uc - m < 0 || vc - m < 0 || uc + m >= rect_size_.width_px || vc + m >= rect_size_.height_px) return false;
  const SurfaceView sv = values(maps, t_us, uc - kPatchRadius, vc - kPatchRadius, uc + kPatchRadius, vc + kPatchRadius);
  std::array<float, kPatchSize> patch{};
  for (int r = 0; r < kPatchSide; ++r) {
    const float* row = sv.at(uc - kPatchRadius, vc - kPatchRadius + r);
    std::copy(row, row + kPatchSide, patch.begin() + r * kPatchSide);
  }
  if (raw_out != nullptr) *raw_out = patch;
  return normalize_patch(patch.data(), kPatchSize, out->data());
}

}  // namespace esvo::frontend
