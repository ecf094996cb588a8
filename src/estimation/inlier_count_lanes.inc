// The lane kernel of inlier_count.cpp, included there twice: inside `#pragma GCC target("arch=x86-64-v4")`
// (namespace v4) and for the baseline ISA (namespace baseline). A GCC target attribute on a wrapper
// would not do: generic vector comparisons are lowered to scalar code before inlining.
// Expects: <cstring>, <algorithm>, inlier_count.hpp, inside namespace esvo::estimation::<anonymous>.

using DoubleX8 = double __attribute__((vector_size(64)));
using MaskX8 = long long __attribute__((vector_size(64)));  // comparison results: -1 (true) or 0 per lane
static_assert(sizeof(DoubleX8) == StereoPointsSoA::kLanes * sizeof(double));

// The lanes of one 8-point block of stereo_residual + is_inlier. The operations and their order are
// those of the scalar code, including Eigen's evaluation of R * X + t in the baseline build (rows 0
// and 1 summed left to right, row 2 as a0 + (a1 + a2); the unit test pins this down bit for bit).
// A lane is an inlier iff z >= kMinProjectionDepthM and both squared errors are below threshold_sq;
// non-finite values fail the comparisons exactly as in the scalar code.
std::uint32_t count_impl(const StereoPointsSoA& pts, const RectifiedStereoCamera& cam,
                                                       const Mat3& R, const Vec3& t, double threshold_sq,
                                                       std::uint32_t must_beat) noexcept {
  const auto n = static_cast<std::uint32_t>(pts.size());
  if (n <= must_beat) return 0;
  const std::uint32_t allowed_failures = n - must_beat - 1;
  const double r00 = R(0, 0), r01 = R(0, 1), r02 = R(0, 2);
  const double r10 = R(1, 0), r11 = R(1, 1), r12 = R(1, 2);
  const double r20 = R(2, 0), r21 = R(2, 1), r22 = R(2, 2);
  const double t0 = t.x(), t1 = t.y(), t2 = t.z();
  const double f = cam.f, cx = cam.cx, cy = cam.cy, b = cam.baseline_m;
  const double* ax = pts.array(0);
  const double* ay = pts.array(1);
  const double* az = pts.array(2);
  const double* aul = pts.array(3);
  const double* avl = pts.array(4);
  const double* aur = pts.array(5);
  const double* avr = pts.array(6);
  constexpr std::uint32_t kLanes = StereoPointsSoA::kLanes;
  std::uint32_t inliers = 0;
  std::uint32_t failures = 0;
  for (std::uint32_t i = 0; i < n; i += kLanes) {
    DoubleX8 X, Y, Z, ul, vl, ur, vr;
    std::memcpy(&X, ax + i, sizeof X);
    std::memcpy(&Y, ay + i, sizeof Y);
    std::memcpy(&Z, az + i, sizeof Z);
    std::memcpy(&ul, aul + i, sizeof ul);
    std::memcpy(&vl, avl + i, sizeof vl);
    std::memcpy(&ur, aur + i, sizeof ur);
    std::memcpy(&vr, avr + i, sizeof vr);
    const DoubleX8 px = ((r00 * X + r01 * Y) + r02 * Z) + t0;
    const DoubleX8 py = ((r10 * X + r11 * Y) + r12 * Z) + t1;
    const DoubleX8 pz = (r20 * X + (r21 * Y + r22 * Z)) + t2;
    const DoubleX8 inv_z = 1.0 / pz;
    const DoubleX8 xl = px * inv_z;
    const DoubleX8 xr = (px - b) * inv_z;
    const DoubleX8 yn = py * inv_z;
    const DoubleX8 e0 = ul - (f * xl + cx);
    const DoubleX8 e1 = vl - (f * yn + cy);
    const DoubleX8 e2 = ur - (f * xr + cx);
    const DoubleX8 e3 = vr - (f * yn + cy);
    const DoubleX8 el = e0 * e0 + e1 * e1;
    const DoubleX8 er = e2 * e2 + e3 * e3;
    const MaskX8 inl = (pz >= kMinProjectionDepthM) & (el < threshold_sq) & (er < threshold_sq);
#if ESVO_LANES_X86_64_V4
    // The lane mask back in a mask register, counted (the x86-64-v4 build).
    const auto block_inliers = static_cast<std::uint32_t>(__builtin_popcount(_mm512_movepi64_mask((__m512i)inl)));
#else
    long long minus_count = 0;
    for (std::uint32_t k = 0; k < kLanes; ++k) minus_count += inl[k];
    const auto block_inliers = static_cast<std::uint32_t>(-minus_count);
#endif
    inliers += block_inliers;
    failures += std::min(kLanes, n - i) - block_inliers;  // the padding lanes are never inliers
    if (failures > allowed_failures) return inliers;  // inliers <= must_beat here
  }
  return inliers;
}

