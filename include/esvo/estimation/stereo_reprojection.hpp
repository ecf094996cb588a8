#pragma once
// Triangulation of feature quads from the previous stereo pair and the stereo reprojection residual
// of a motion hypothesis, with its analytic Jacobian. All in rectified coordinates.
//
//   X   = cam.triangulate(prev_left, prev_left.x - prev_right.x)      (previous rectified-left frame)
//   p   = T_cur_prev * X = (x, y, z)                                  (current rectified-left frame)
//   r   = [ u_L - (f x/z + cx),  v_L - (f y/z + cy),  u_R - (f (x-b)/z + cx),  v_R - (f y/z + cy) ]
//
// Perturbation: left-multiplicative, T ← exp(δ) · T with δ = (ν, ω) (se3.hpp). Then
//   dp/dδ = [ I | -p^ ],   dπ_L/dp = f/z [1 0 -x/z; 0 1 -y/z],   dπ_R/dp = f/z [1 0 -(x-b)/z; 0 1 -y/z],
//   dr/dδ = -[dπ_L/dp; dπ_R/dp] · dp/dδ   (4×6).

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "esvo/estimation/estimation_config.hpp"
#include "esvo/geometry/se3.hpp"
#include "esvo/geometry/stereo_features.hpp"

namespace esvo::estimation {

using Mat46 = Eigen::Matrix<double, 4, 6>;

// Points closer than this to the current camera plane (z, metres) cannot be projected.
inline constexpr double kMinProjectionDepthM = 1e-6;

// One usable quad: its 3D point in the previous rectified-left frame and its current observations.
struct StereoPoint {
  Vec3 X_prev = Vec3::Zero();
  Vec4 obs_cur = Vec4::Zero();   // (u_L, v_L, u_R, v_R) at the current time
  Vec4 obs_prev = Vec4::Zero();  // (u_L, v_L, u_R, v_R) at the previous time (X_prev's stereo pair)
  std::uint32_t quad_index = 0;  // index into the quads vector it came from
};

// The 3D point of a quad's previous stereo pair; nullopt if a coordinate is not finite or the
// disparity is below `config.min_disparity_px`.
[[nodiscard]] std::optional<Vec3> triangulate_quad(const QuadMatch& quad, const RectifiedStereoCamera& camera,
                                                   const TriangulationConfig& config) noexcept;

// The usable quads, in input order, written into `out` (cleared first; a reused buffer).
void triangulate_quads(const std::vector<QuadMatch>& quads, const RectifiedStereoCamera& camera,
                       const TriangulationConfig& config, std::vector<StereoPoint>* out);

// Residual r (observed minus predicted, pixels) of one point under T_cur_prev and optionally its
// Jacobian dr/dδ. Returns false (outputs unspecified) when the point lands at z < kMinProjectionDepthM.
[[nodiscard]] inline bool stereo_residual(const RectifiedStereoCamera& camera, const Mat3& R_cur_prev,
                                          const Vec3& t_cur_prev, const StereoPoint& point, Vec4* residual,
                                          Mat46* jacobian = nullptr) noexcept {
  const Vec3 p = R_cur_prev * point.X_prev + t_cur_prev;
  const double z = p.z();
  if (!(z >= kMinProjectionDepthM)) return false;
  const double inv_z = 1.0 / z;
  const double f = camera.f;
  const double xl = p.x() * inv_z;
  const double xr = (p.x() - camera.baseline_m) * inv_z;
  const double yn = p.y() * inv_z;
  (*residual)(0) = point.obs_cur(0) - (f * xl + camera.cx);
  (*residual)(1) = point.obs_cur(1) - (f * yn + camera.cy);
  (*residual)(2) = point.obs_cur(2) - (f * xr + camera.cx);
  (*residual)(3) = point.obs_cur(3) - (f * yn + camera.cy);
  if (jacobian != nullptr) {
    // d(pred)/dp rows (times f/z): L_u = [1 0 -xl], v = [0 1 -yn], R_u = [1 0 -xr].
    // d(pred)/dδ = d(pred)/dp · [I | -p^];  row a·[I | -p^] = [a | (p × a)] since a·(-p^ w) = (p × a)·w.
    const double fz = f * inv_z;
    const Vec3 a_lu(fz, 0.0, -fz * xl);
    const Vec3 a_v(0.0, fz, -fz * yn);
    const Vec3 a_ru(fz, 0.0, -fz * xr);
    Mat46& J = *jacobian;
    J.block<1, 3>(0, 0) = -a_lu.transpose();
    J.block<1, 3>(0, 3) = -p.cross(a_lu).transpose();
    J.block<1, 3>(1, 0) = -a_v.transpose();
    J.block<1, 3>(1, 3) = -p.cross(a_v).transpose();
    J.block<1, 3>(2, 0) = -a_ru.transpose();
    J.block<1, 3>(2, 3) = -p.cross(a_ru).transpose();
    J.row(3) = J.row(1);
  }
  return true;
}

// Convenience overload on an SE3.
[[nodiscard]] inline bool stereo_residual(const RectifiedStereoCamera& camera, const SE3& T_cur_prev,
                                          const StereoPoint& point, Vec4* residual,
                                          Mat46* jacobian = nullptr) noexcept {
  return stereo_residual(camera, T_cur_prev.rotation_matrix(), T_cur_prev.translation(), point, residual, jacobian);
}

// The inlier test: max(|r_left|, |r_right|) < threshold, i.e. the point reprojects within the
// threshold in BOTH current images. Squared form for speed.
[[nodiscard]] inline bool is_inlier(const Vec4& r, double threshold_sq) noexcept {
  const double el = r(0) * r(0) + r(1) * r(1);
  const double er = r(2) * r(2) + r(3) * r(3);
  return el < threshold_sq && er < threshold_sq;
}

}  // namespace esvo::estimation
