#pragma once
// Time-surface patches on the stereo-rectified grid, computed only where they are needed, and ZNCC.
//
// tau(x, t) = exp(-(t - t_last(x)) / decay), t_last of either polarity (0 where no event ever came);
// exp comes from a table with linear interpolation (absolute error < 2e-6, 0 beyond 20 decays).
// A rectified pixel (u, v) samples the raw maps at the NEAREST raw pixel of rect_to_raw(u, v), or
// (sampling = bilinear) interpolates tau — never timestamps, which would mix two fronts across an
// edge — between the four raw pixels around it; a rectified pixel without raw pixels reads 0.
// Smoothing box3 = the 3x3 mean on the rectified grid under each descriptor sample (without it a
// literal prototype found almost no matches, README "Method"): a 5x5 descriptor reads a 7x7 window.

#include <array>
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "esvo/frontend/arc_star.hpp"
#include "esvo/frontend/frontend_config.hpp"
#include "esvo/geometry/stereo_rig.hpp"

namespace esvo::frontend {

inline constexpr int kPatchRadius = 2;
inline constexpr int kPatchSide = 2 * kPatchRadius + 1;
inline constexpr int kPatchSize = kPatchSide * kPatchSide;

// Zero-mean, unit-norm 5x5 patch (row-major): ZNCC of two descriptors = their dot product.
using Descriptor = std::array<float, kPatchSize>;
// The same 5x5 patch before normalisation (time-surface values in [0, 1]).
using RawPatch = std::array<float, kPatchSize>;

// ZNCC of two raw patches of n values in [-1, 1]; 0 if either is constant (no NaN).
[[nodiscard]] double zncc(const float* a, const float* b, int n) noexcept;
// Subtracts the mean and divides by the norm; false (out unchanged) if the patch is (nearly) constant.
[[nodiscard]] bool normalize_patch(const float* in, int n, float* out) noexcept;
// ZNCC of two normalised descriptors.
[[nodiscard]] inline double descriptor_score(const Descriptor& a, const Descriptor& b) noexcept {
  float s = 0.0F;
  for (int i = 0; i < kPatchSize; ++i) s += a[static_cast<std::size_t>(i)] * b[static_cast<std::size_t>(i)];
  return static_cast<double>(s);
}
// 3x3 mean: `in` is rows x cols (row-major), `out` (rows-2) x (cols-2).
void box3(const float* in, int cols, int rows, float* out) noexcept;

// Windows whose sum of squared deviations is at most this are flat (ZNCC 0); the same threshold as
// normalize_patch's (its standard deviation 1e-4).
inline constexpr double kFlatWindowSs = 1e-8 * kPatchSize;

namespace detail {
// The row loops behind RectifiedTimeSurface's memo: each X_row runs the kernels of active_isa()
// (kernels/time_surface_rows.cpp) and X_row_scalar, its plain C++ twin, for the rest; the same bits.

// tau from the table of exp(-k / kExpSteps), k in [0, kExpTableSize), with linear interpolation:
// tau_of_age(dt) for an age dt >= 0 (branch-free; 0 beyond kExpRange decay constants or unless valid).
inline constexpr int kExpRange = 20;
inline constexpr int kExpSteps = 256;
inline constexpr std::size_t kExpTableSize = static_cast<std::size_t>(kExpRange) * kExpSteps + 2;
[[nodiscard]] float tau_of_age(std::int64_t dt, bool valid, double inv_decay, const float* table) noexcept;
// out[k] = tau_of_age(max(t_us - max(t_last[2k], t_last[2k + 1]), 0), true) for k in [0, n) (t_last as
// ArcStarDetector::t_last_data(); |t_us|, |t_last| < 2^61).
void raw_tau_row(const std::int64_t* t_last, std::size_t n, std::int64_t t_us, double inv_decay, const float* table,
                 float* out) noexcept;
void raw_tau_row_scalar(const std::int64_t* t_last, std::size_t n, std::int64_t t_us, double inv_decay,
                        const float* table, float* out) noexcept;

inline constexpr int kBilerpBlock = 16;   // rect pixels per block of bilerp_row()'s AVX-512 path
inline constexpr int kBilerpMaxRows = 4;  // raw rows of top-left corners a block may span
inline constexpr int kBilerpRun = 32;     // raw values per row a block reads (cells' x within 30)
// How a block of kBilerpBlock rect pixels reads its cells' corners. rows = 0: by gathers. Else every
// cell is valid, its top-left corner lies in raw rows y0 .. y0 + rows - 1 and columns x0 .. x0 + 30
// (base = y0 * rw + x0), and `below[k]` has bit i set if pixel i's corner lies in a row > y0 + k:
// the block loads runs of kBilerpRun values at base + r * rw (r = 0 .. rows) and permutes them.
struct BilerpBlock {
  std::int32_t base = 0;
  std::uint16_t below[kBilerpMaxRows - 1] = {};
  std::uint8_t rows = 0;
};
// The n / kBilerpBlock full blocks of cells cell[0, n) (raw row stride rw), their runs within
// [0, tau_size) (else rows = 0).
void plan_bilerp_blocks(const std::int32_t* cell, int n, std::int32_t rw, std::size_t tau_size,
                        BilerpBlock* out) noexcept;
// dst[q] = the bilinear interpolation at (fx[q], fy[q]) of tau[c], tau[c + 1], tau[c + rw], tau[c + rw + 1],
// c = cell[q] (0 where c < 0), for q in [0, n). `blocks` (used at Isa::Avx512): plan_bilerp_blocks() of
// the same cells, rw and tau.
void bilerp_row(const std::int32_t* cell, const BilerpBlock* blocks, const float* fx, const float* fy, int n,
                const float* tau, std::int32_t rw, float* dst) noexcept;
void bilerp_row_scalar(const std::int32_t* cell, const float* fx, const float* fy, int n, const float* tau,
                       std::int32_t rw, float* dst) noexcept;
// dst[q] = tau[index[q]] (0 where index[q] < 0) for q in [0, n) (nearest sampling); `blocks`: as for
// bilerp_row(), planned from the same indices (conservatively: a planned block may read one run more).
void nearest_row(const std::int32_t* index, const BilerpBlock* blocks, int n, const float* tau, std::int32_t rw,
                 float* dst) noexcept;
void nearest_row_scalar(const std::int32_t* index, int n, const float* tau, float* dst) noexcept;
}  // namespace detail

// One frame's memoised surface of one camera, in absolute rectified pixels (index v * stride + u).
// Valid until the next call on the surface with other maps, maps generation or time.
struct SurfaceView {
  const float* value = nullptr;  // the (smoothed) time-surface value: what block() returns there
  const double* mean = nullptr;  // mean of the 5x5 window of `value` centred at (u, v)
  const double* ss = nullptr;    // that window's sum of squared deviations (flat if <= kFlatWindowSs)
  std::ptrdiff_t stride = 0;
  [[nodiscard]] const float* at(int u, int v) const noexcept { return value + v * stride + u; }
  [[nodiscard]] std::ptrdiff_t index(int u, int v) const noexcept { return v * stride + u; }
};

// The rectified view of one camera's event maps.
class RectifiedTimeSurface {
 public:
  RectifiedTimeSurface() = default;
  // `lut` must have been built for a raw sensor of the maps' size (checked: esvo::Error).
  RectifiedTimeSurface(const RectificationLut& lut, SensorSize raw_size, const TimeSurfaceConfig& config);

  [[nodiscard]] const SensorSize& rect_size() const noexcept { return rect_size_; }
  // Margin the descriptor window needs around its centre (2, or 3 with box3).
  [[nodiscard]] int margin() const noexcept { return kPatchRadius + (smooth_ ? 1 : 0); }
  // Nearest raw flat index seen by rectified pixel (u, v); -1 if none.
  [[nodiscard]] std::int32_t raw_index(int u, int v) const noexcept {
    return raw_index_[static_cast<std::size_t>(v) * static_cast<std::size_t>(rect_size_.width_px) +
                      static_cast<std::size_t>(u)];
  }
  // tau on rect pixels [u0, u0 + cols) x [v0, v0 + rows), all inside the rectified image.
  void sample(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols, int rows,
              float* out) const noexcept;
  // The (smoothed) time-surface values of a rect block: the values a descriptor centred at (u, v)
  // reads are block[(v - v0) * cols + (u - u0)]. `scratch` is reused. Block must satisfy
  // u0 - s >= 0, u0 + cols + s <= W (same for v), s = margin() - 2.
  void block(const ArcStarDetector& maps, std::int64_t t_us, int u0, int v0, int cols, int rows,
             std::vector<float>* scratch, std::vector<float>* out) const;
  // The normalised descriptor centred at rect pixel (uc, vc); false if the window leaves the
  // rectified image or the patch is flat (e.g. no events).
  // `raw` (optional) receives the patch before normalisation.
  [[nodiscard]] bool descriptor(const ArcStarDetector& maps, std::int64_t t_us, int uc, int vc, Descriptor* out,
                                RawPatch* raw = nullptr) const;

  // The memo behind the matchers (same values as block(), computed once per frame in tiles):
  // values() makes `value` valid on [u_lo, u_hi] x [v_lo, v_hi] (inclusive; margin() - 2 inside the
  // image); windows() makes `mean` / `ss` valid for the window centres [u_lo, u_hi] x [v_lo, v_hi]
  // (margin() inside the image) and `value` on the centres +-2. The window sums are taken in the
  // order of a block scan (5 values per row as doubles, then 5 row sums), so they are exact copies.
  [[nodiscard]] SurfaceView values(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                   int v_hi) const;
  [[nodiscard]] SurfaceView windows(const ArcStarDetector& maps, std::int64_t t_us, int u_lo, int v_lo, int u_hi,
                                    int v_hi) const;
  // windows() of the whole image: afterwards values() and windows() with the same maps (unchanged)
  // and time only read the memo, so several threads may call them (and the matchers) at once.
  void prepare_frame(const ArcStarDetector& maps, std::int64_t t_us) const;

 private:
  SensorSize rect_size_;
  static constexpr int kExpRange = detail::kExpRange;  // tau = 0 beyond 20 decay constants (e^-20 = 2e-9)
  static constexpr int kExpSteps = detail::kExpSteps;  // table entries per decay constant
  std::vector<std::int32_t> raw_index_;
  // Bilinear sampling: top-left raw pixel of the 2x2 cell (-1: none) and the weights along x / y.
  bool bilinear_ = false;
  std::vector<std::int32_t> cell_index_;
  std::vector<float> cell_fx_, cell_fy_;
  std::vector<detail::BilerpBlock> cell_blocks_;  // per rect row, its full blocks of cells (bilinear) or raw
                                                  // indices (nearest): detail::plan_bilerp_blocks
  int blocks_per_row_ = 0;
  int raw_width_ = 0;
  std::vector<std::pair<int, int>> cell_rows_;        // per row of tiles: raw rows [lo, hi] its cells read
  mutable std::vector<float> raw_tau_;                // raw tau per raw pixel (rows valid per stamp)
  mutable std::vector<std::uint32_t> raw_row_stamp_;  // per raw row: the frame_ its raw_tau_ is for
  std::vector<float> exp_table_;                      // exp(-k / kExpSteps)
  // Memo of tau per rectified pixel for one (maps, maps generation, t) — overlapping searches of one
  // frame sample each pixel once. stamp_[pixel] == stamp_now_ marks a valid entry.
  mutable std::vector<float> cache_;
  mutable std::vector<std::uint32_t> stamp_;
  mutable std::uint32_t stamp_now_ = 0;
  mutable const ArcStarDetector* cache_maps_ = nullptr;
  mutable std::uint64_t cache_generation_ = 0;
  mutable std::int64_t cache_t_ = 0;
  // Tile memo (kTileW x kTileH pixels) of the values and window statistics, keyed like the pixel memo.
  // Tiles span whole rows of the usual sensors (measured: faster than 8x8 or 16x8 tiles, because the
  // raw maps are then read in long sequential runs, which the hardware prefetcher follows), and 32
  // rows (the matchers read nearly every tile of a frame; a window tile's row sums cover its rows + 4,
  // so taller tiles compute fewer of them twice: windows of a whole MVSEC / DSEC frame 7 % faster
  // than with 8 rows).
  static constexpr int kTileW = 1024;
  static constexpr int kTileH = 32;
  void begin_frame(const ArcStarDetector& maps, std::int64_t t_us) const;
  [[nodiscard]] float tau(const ArcStarDetector& maps, std::int64_t t_us, std::size_t j) const noexcept;
  [[nodiscard]] float tau_raw(const ArcStarDetector& maps, std::int64_t t_us, std::size_t pixel) const noexcept;
  void ensure_tau(int tx, int ty) const;
  void ensure_values(int tx, int ty) const;
  void ensure_windows(int tx, int ty) const;
  [[nodiscard]] SurfaceView view() const noexcept {
    return {value_.data(), mean_.data(), ss_.data(), rect_size_.width_px};
  }
  int tiles_x_ = 0, tiles_y_ = 0;
  mutable std::vector<float> tau_;                                             // unsmoothed tau per pixel (box3 only)
  mutable std::vector<float> value_;                                           // per pixel
  mutable std::vector<double> mean_;                                           // per window centre
  mutable std::vector<double> ss_;                                             // per window centre
  mutable std::vector<double> hsum_, hsq_;                                     // row sums of one tile (scratch)
  mutable std::vector<std::uint32_t> tau_stamp_, value_stamp_, window_stamp_;  // per tile
  mutable std::uint32_t frame_ = 0;
  mutable const ArcStarDetector* frame_maps_ = nullptr;
  mutable std::uint64_t frame_generation_ = 0;
  mutable std::int64_t frame_t_ = 0;
  double inv_decay_ = 0.0;
  bool smooth_ = true;
};

}  // namespace esvo::frontend
