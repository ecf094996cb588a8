#pragma once
// The RANSAC inlier count, vectorised: a structure-of-arrays copy of the StereoPoints and a kernel
// that scores a pose on 8 points per step (at active_isa()), each lane doing exactly the IEEE
// operations of the plain C++ twin count_inliers_scalar in its order (tested bit for bit).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "esvo/estimation/stereo_reprojection.hpp"

namespace esvo::estimation {

// The points' X_prev and obs_cur as seven arrays (x, y, z, u_L, v_L, u_R, v_R), each padded with
// unprojectable points (NaN) to a multiple of kLanes. A reused buffer: assign() does not allocate
// once it has held as many points.
class StereoPointsSoA {
 public:
  static constexpr std::size_t kLanes = 8;
  static constexpr std::size_t kArrays = 7;

  void assign(std::span<const StereoPoint> points);
  [[nodiscard]] std::size_t size() const noexcept { return size_; }
  // Padded length of each array (a multiple of kLanes).
  [[nodiscard]] std::size_t stride() const noexcept { return stride_; }
  // Array k in (x, y, z, u_L, v_L, u_R, v_R).
  [[nodiscard]] const double* array(std::size_t k) const noexcept { return data_.data() + k * stride_; }

 private:
  std::vector<double> data_;
  std::size_t size_ = 0;
  std::size_t stride_ = 0;
};

// Number of points p with stereo_residual(camera, R, t, p, &r) && is_inlier(r, threshold_sq), or a
// value <= must_beat as soon as that number cannot exceed must_beat any more (exact whenever it is
// returned above must_beat; with must_beat = 0 it is always exact).
[[nodiscard]] std::uint32_t count_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera,
                                          const Mat3& R, const Vec3& t, double threshold_sq,
                                          std::uint32_t must_beat) noexcept;

// Indices of the points p with stereo_residual(camera, R, t, p, &r) && is_inlier(r, threshold_sq), in
// ascending order, written into `out` (cleared first).
void collect_inliers(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R, const Vec3& t,
                     double threshold_sq, std::vector<std::uint32_t>* out);
// The plain C++ twins of the two kernels (kernels/inlier_count_lanes.cpp, which must equal them bit for
// bit; Isa::Scalar runs them): per point p = R X + t with rows 0 and 1 summed left to right and row 2
// as a0 + (a1 + a2), then the residuals of stereo_residual, their squared norms as e0² + e1² per view,
// compared with threshold_sq; count_inliers_scalar tests its early exit once per kLanes points.
[[nodiscard]] std::uint32_t count_inliers_scalar(const StereoPointsSoA& points, const RectifiedStereoCamera& camera,
                                                 const Mat3& R, const Vec3& t, double threshold_sq,
                                                 std::uint32_t must_beat) noexcept;
void collect_inliers_scalar(const StereoPointsSoA& points, const RectifiedStereoCamera& camera, const Mat3& R,
                            const Vec3& t, double threshold_sq, std::vector<std::uint32_t>* out);

}  // namespace esvo::estimation
