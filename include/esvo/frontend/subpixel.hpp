#pragma once
// Sub-pixel refinement of a dense search's best integer position: a parabola through the neighbouring
// scores, or Lucas-Kanade on the bilinearly interpolated time surface.

#include "esvo/common/types.hpp"
#include "esvo/frontend/time_surface.hpp"

namespace esvo::frontend {

// The offset in [-0.5, 0.5] of the vertex of the parabola through the scores (-1, sm), (0, s0), (1, sp);
// 0 unless it is a maximum (sm - 2 s0 + sp < 0).
[[nodiscard]] double parabola_offset(double sm, double s0, double sp) noexcept;

// Lucas-Kanade refinement: the shift (dx, dy) of the 5x5 window whose top-left sample is (q0, r0) in
// `block` (cols x rows) minimising sum_i (a * I(x_i + shift) + b - desc_i)^2 with I bilinear, by
// Gauss-Newton from zero (dy fixed at 0 unless `two_d`). False if it leaves |shift| <= 1 or the
// window +-2 px leaves the block, or the system is degenerate.
[[nodiscard]] bool refine_lk(const Descriptor& desc, const float* block, int cols, int rows, int q0, int r0, bool two_d,
                             Vec2* shift) noexcept;

// The same on raw time-surface values, without gain or offset: minimises sum_i (I(x_i + shift) - raw_i)^2.
// A time surface moved at constant velocity is the old one shifted, values unchanged
// (tau_cur(x + v dt) = tau_prev(x)); a gain would also absorb any shift of an exponential trail
// (exp(a (x + s)) = e^(a s) exp(a x)), so the gain-invariant fit slides towards its start (the
// zero-motion bias of ZNCC on time surfaces). Used by temporal matching with score = ssd.
[[nodiscard]] bool refine_lk_raw(const RawPatch& raw, const float* block, int cols, int rows, int q0, int r0,
                                 Vec2* shift) noexcept;

}  // namespace esvo::frontend
