#include "esvo/frontend/time_surface.hpp"

#include <algorithm>
#include <cmath>

#include "esvo/common/check.hpp"

namespace esvo::frontend {
namespace {

// Patches whose standard deviation is below this are flat: no reliable match (tau lies in [0, 1]).
constexpr double kFlatNorm = 1e-4;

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
  exp_table_.resize(static_cast<std::size_t>(kExpRange * kExpSteps) + 2);
  for (std::size_t k = 0; k < exp_table_.size(); ++k) {
    exp_table_[k] = static_cast<float>(std::exp(-static_cast<double>(k) / kExpSteps));
  }
  const int w = rect_size_.width_px, h = rect_size_.height_px;
  cache_.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0.0F);
  stamp_.assign(cache_.size(), 0U);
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
}

void RectifiedTimeSurface::sample(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols,
                                  int rows, float* out) const noexcept {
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
    const std::size_t base = static_cast<std::size_t>(v0 + r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u0);
    float* o = out + static_cast<std::ptrdiff_t>(r) * cols;
    for (int q = 0; q < cols; ++q) {
      const std::size_t j = base + static_cast<std::size_t>(q);
      if (stamp_[j] == stamp_now_) {
        o[q] = cache_[j];
        continue;
      }
      const auto tau_at = [&](std::size_t pixel) {
        const std::int64_t tl = maps.t_latest(pixel);
        const std::int64_t dt = t_us > tl ? t_us - tl : 0;
        // exp(-x) from the table with linear interpolation (|error| < 2e-6); 0 beyond kExpRange.
        const double x = static_cast<double>(dt) * inv_decay_ * kExpSteps;
        if (x >= kExpRange * kExpSteps) return 0.0F;
        const auto k = static_cast<std::size_t>(x);
        const float frac = static_cast<float>(x - static_cast<double>(k));
        return exp_table_[k] + frac * (exp_table_[k + 1] - exp_table_[k]);
      };
      float value = 0.0F;
      if (bilinear_) {
        const std::int32_t c = cell_index_[j];
        if (c >= 0) {
          const auto p = static_cast<std::size_t>(c);
          const auto rw = static_cast<std::size_t>(raw_width_);
          const float fx = cell_fx_[j], fy = cell_fy_[j];
          const float top = tau_at(p) + fx * (tau_at(p + 1) - tau_at(p));
          const float bottom = tau_at(p + rw) + fx * (tau_at(p + rw + 1) - tau_at(p + rw));
          value = top + fy * (bottom - top);
        }
      } else {
        const std::int32_t i = raw_index_[j];
        if (i >= 0) value = tau_at(static_cast<std::size_t>(i));
      }
      cache_[j] = value;
      stamp_[j] = stamp_now_;
      o[q] = value;
    }
  }
}

void RectifiedTimeSurface::block(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols,
                                 int rows, std::vector<float>* scratch, std::vector<float>* out) const {
  out->resize(static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows));
  if (!smooth_) {
    sample(maps, t_us, u0, v0, cols, rows, out->data());
    return;
  }
  scratch->resize(static_cast<std::size_t>(cols + 2) * static_cast<std::size_t>(rows + 2));
  sample(maps, t_us, u0 - 1, v0 - 1, cols + 2, rows + 2, scratch->data());
  box3(scratch->data(), cols + 2, rows + 2, out->data());
}

bool RectifiedTimeSurface::descriptor(const ArcStarDetector& maps, std::int64_t t_us, int uc, int vc,
                                      Descriptor* out, RawPatch* raw_out) const {
  const int m = margin();
  if (uc - m < 0 || vc - m < 0 || uc + m >= rect_size_.width_px || vc + m >= rect_size_.height_px) return false;
  std::array<float, (kPatchSide + 2) * (kPatchSide + 2)> raw{};
  std::array<float, kPatchSize> patch{};
  if (smooth_) {
    sample(maps, t_us, uc - m, vc - m, kPatchSide + 2, kPatchSide + 2, raw.data());
    box3(raw.data(), kPatchSide + 2, kPatchSide + 2, patch.data());
  } else {
    sample(maps, t_us, uc - m, vc - m, kPatchSide, kPatchSide, patch.data());
  }
  if (raw_out != nullptr) *raw_out = patch;
  return normalize_patch(patch.data(), kPatchSize, out->data());
}

}  // namespace esvo::frontend
