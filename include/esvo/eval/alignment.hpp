#pragma once
// Trajectory alignment as rpg_trajectory_evaluation (align_utils.alignTrajectory and
// align_trajectory.align_umeyama): find s, R, t with  p_ref ≈ s · R · p_est + t.
//
//   sim3    Umeyama with scale over the first n matched positions (n = all when align_frames = -1;
//           at least 2 frames).
//   se3     Umeyama with known scale (s = 1); n = 1 uses the first pose only: R = R_ref0 · R_est0ᵀ,
//           t = p_ref0 - R p_est0 (rpg's intent; its own n = 1 code path crashes).
//   posyaw  rotation about z only + translation; n = 1 uses the yaw of R_est0 · R_ref0ᵀ from the
//           first pose; otherwise the best yaw of Σ (p_est - μ_est)(p_ref - μ_ref)ᵀ.
//   none    s = 1, R = I, t = 0.
// Umeyama: Σ = (1/n) Σ (m - μ_m)(d - μ_d)ᵀ = U D Vᵀ, S = diag(1, 1, det(U)det(V) < 0 ? -1 : 1),
// R = U S Vᵀ, s = tr(D S) / σ_d², σ_d² = (1/n) Σ ‖d - μ_d‖², t = μ_m - s R μ_d.

#include <span>

#include "esvo/eval/eval_config.hpp"
#include "esvo/geometry/se3.hpp"

namespace esvo::eval {

struct AlignmentTransform {
  double scale = 1.0;
  Mat3 R_ref_est = Mat3::Identity();
  Vec3 t_ref_est = Vec3::Zero();
  int frames_used = 0;  // matched poses the alignment was computed from

  [[nodiscard]] Vec3 apply(const Vec3& p_est) const { return scale * (R_ref_est * p_est) + t_ref_est; }
};

// `align_frames` = -1 for all poses; values larger than the number of poses are clamped. Throws
// ConfigError if sim3 is asked with align_frames = 1 (or 0), DataError if there are no poses.
[[nodiscard]] AlignmentTransform align_trajectory(std::span<const Vec3> p_est, std::span<const Vec3> p_ref,
                                                  std::span<const Mat3> R_est, std::span<const Mat3> R_ref,
                                                  Alignment method, int align_frames);

// Umeyama (model = s R data + t) on all given points; `known_scale` fixes s = 1, `yaw_only`
// replaces R by the best rotation about z.
[[nodiscard]] AlignmentTransform umeyama(std::span<const Vec3> model, std::span<const Vec3> data, bool known_scale,
                                         bool yaw_only);

// The yaw θ maximising trace(Rz(θ) C): θ = π/2 - atan2(C00 + C11, C01 - C10).
[[nodiscard]] double best_yaw(const Mat3& C);
[[nodiscard]] Mat3 rot_z(double theta);

}  // namespace esvo::eval
