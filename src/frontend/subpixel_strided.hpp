#pragma once
// refine_lk and refine_lk_raw (subpixel.hpp) on a block with its own row stride (a surface view), and
// with the iteration limits of the caller's configuration.

#include <cstddef>

#include "esvo/frontend/frontend_config.hpp"
#include "esvo/frontend/time_surface.hpp"
#include "lk.hpp"

namespace esvo::frontend {

bool refine_lk_raw_strided(const RawPatch& raw, const float* block, std::ptrdiff_t stride, int cols, int rows, int q0,
                           int r0, Vec2* shift, int max_iterations = kLkMaxIterations,
                           double min_step_px = kLkMinStepPx) noexcept;

}  // namespace esvo::frontend
