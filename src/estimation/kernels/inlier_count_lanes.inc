// The lane kernel(s) of inlier_count.cpp, included there twice: under `#pragma GCC target`
// "arch=x86-64-v4" (namespace v4) and "arch=x86-64-v3" (namespace v3) (isa_builds.inc). A target
// attribute on a wrapper would not do: GCC lowers generic vector comparisons to scalar code before
// inlining.
// Expects: <cstring>, <algorithm>, inlier_count.hpp, inside namespace esvo::estimation::<anonymous>.

using DoubleX8 = double __attribute__((vector_size(64)));
using MaskX8 = long long __attribute__((vector_size(64)));  // comparison results: -1 (true) or 0 per lane
static_assert(sizeof(DoubleX8) == StereoPointsSoA::kLanes * sizeof(double));

// The lanes of one 8-point block of count_inliers_scalar's test (inlier_count.cpp): its operations in
// its order. A lane is an inlier iff z >= kMinProjectionDepthM and both squared errors are below
// threshold_sq; non-finite values fail the comparisons exactly as in the twin.
struct BlockTest {
  double r00, r01, r02, r10, r11, r12, r20, r21, r22, t0, t1, t2;
  double f, cx, cy, b, threshold_sq;
  const double* a[StereoPointsSoA::kArrays];

  BlockTest(const StereoPointsSoA& pts, const RectifiedStereoCamera& cam, const Mat3& R, const Vec3& t,
            double thr_sq) noexcept
      : r00(R(0, 0)),
        r01(R(0, 1)),
        r02(R(0, 2)),
        r10(R(1, 0)),
        r11(R(1, 1)),
        r12(R(1, 2)),
        r20(R(2, 0)),
        r21(R(2, 1)),
        r22(R(2, 2)),
        t0(t.x()),
        t1(t.y()),
        t2(t.z()),
        f(cam.f),
        cx(cam.cx),
        cy(cam.cy),
        b(cam.baseline_m),
        threshold_sq(thr_sq) {
    for (std::size_t k = 0; k < StereoPointsSoA::kArrays; ++k) a[k] = pts.array(k);
  }

  [[gnu::always_inline]] MaskX8 operator()(std::uint32_t i) const noexcept {
    DoubleX8 X, Y, Z, ul, vl, ur, vr;
    std::memcpy(&X, a[0] + i, sizeof X);
    std::memcpy(&Y, a[1] + i, sizeof Y);
    std::memcpy(&Z, a[2] + i, sizeof Z);
    std::memcpy(&ul, a[3] + i, sizeof ul);
    std::memcpy(&vl, a[4] + i, sizeof vl);
    std::memcpy(&ur, a[5] + i, sizeof ur);
    std::memcpy(&vr, a[6] + i, sizeof vr);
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
    return (pz >= kMinProjectionDepthM) & (el < threshold_sq) & (er < threshold_sq);
  }
};

// The lanes of a block mask as bits (lane k: bit k).
[[gnu::always_inline]] inline unsigned lane_bits(MaskX8 m) noexcept {
#if ESVO_LANES_X86_64_V4
  return _mm512_movepi64_mask((__m512i)m);  // back in a mask register (the x86-64-v4 build)
#else
  unsigned bits = 0;
  for (unsigned k = 0; k < StereoPointsSoA::kLanes; ++k) bits |= m[k] != 0 ? 1U << k : 0U;
  return bits;
#endif
}

std::uint32_t count_impl(const StereoPointsSoA& pts, const RectifiedStereoCamera& cam, const Mat3& R, const Vec3& t,
                         double threshold_sq, std::uint32_t must_beat) noexcept {
  const auto n = static_cast<std::uint32_t>(pts.size());
  if (n <= must_beat) return 0;
  const std::uint32_t allowed_failures = n - must_beat - 1;
  const BlockTest test(pts, cam, R, t, threshold_sq);
  constexpr std::uint32_t kLanes = StereoPointsSoA::kLanes;
  std::uint32_t inliers = 0;
  std::uint32_t failures = 0;
  for (std::uint32_t i = 0; i < n; i += kLanes) {
    const auto block_inliers = static_cast<std::uint32_t>(__builtin_popcount(lane_bits(test(i))));
    inliers += block_inliers;
    failures += std::min(kLanes, n - i) - block_inliers;  // the padding lanes are never inliers
    if (failures > allowed_failures) return inliers;      // inliers <= must_beat here
  }
  return inliers;
}

void collect_impl(const StereoPointsSoA& pts, const RectifiedStereoCamera& cam, const Mat3& R, const Vec3& t,
                  double threshold_sq, std::vector<std::uint32_t>* out) {
  out->clear();
  const auto n = static_cast<std::uint32_t>(pts.size());
  const BlockTest test(pts, cam, R, t, threshold_sq);
  for (std::uint32_t i = 0; i < n; i += StereoPointsSoA::kLanes) {
    for (unsigned bits = lane_bits(test(i)); bits != 0; bits &= bits - 1) {
      out->push_back(i + static_cast<std::uint32_t>(__builtin_ctz(bits)));  // padding lanes: never set
    }
  }
}
