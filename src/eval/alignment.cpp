#include "esvo/eval/alignment.hpp"

#include <fmt/format.h>

#include <Eigen/SVD>
#include <cmath>
#include <numbers>

#include "esvo/common/error.hpp"

namespace esvo::eval {

double best_yaw(const Mat3& C) {
  const double A = C(0, 1) - C(1, 0);
  const double B = C(0, 0) + C(1, 1);
  return std::numbers::pi / 2.0 - std::atan2(B, A);
}

Mat3 rot_z(double theta) {
  const double c = std::cos(theta);
  const double s = std::sin(theta);
  Mat3 R;
  R << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return R;
}

AlignmentTransform umeyama(std::span<const Vec3> model, std::span<const Vec3> data, bool known_scale, bool yaw_only) {
  const std::size_t n = model.size();
  if (n == 0 || data.size() != n) throw DataError("alignment: no matched poses to align");
  const double nd = static_cast<double>(n);
  Vec3 mu_m = Vec3::Zero();
  Vec3 mu_d = Vec3::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    mu_m += model[i];
    mu_d += data[i];
  }
  mu_m /= nd;
  mu_d /= nd;
  Mat3 C = Mat3::Zero();     // (1/n) Σ (m - μ_m)(d - μ_d)ᵀ
  Mat3 C_dm = Mat3::Zero();  // Σ (d - μ_d)(m - μ_m)ᵀ (for the yaw-only rotation)
  double sigma2 = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3 m = model[i] - mu_m;
    const Vec3 d = data[i] - mu_d;
    C += m * d.transpose();
    C_dm += d * m.transpose();
    sigma2 += d.squaredNorm();
  }
  C /= nd;
  sigma2 /= nd;

  const Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Mat3& U = svd.matrixU();
  const Mat3& V = svd.matrixV();
  Mat3 S = Mat3::Identity();
  if (U.determinant() * V.determinant() < 0.0) S(2, 2) = -1.0;

  AlignmentTransform out;
  out.frames_used = static_cast<int>(n);
  out.R_ref_est = yaw_only ? rot_z(best_yaw(C_dm)) : Mat3(U * S * V.transpose());
  out.scale = known_scale ? 1.0 : (svd.singularValues().asDiagonal() * S).trace() / sigma2;
  out.t_ref_est = mu_m - out.scale * (out.R_ref_est * mu_d);
  return out;
}

AlignmentTransform align_trajectory(std::span<const Vec3> p_est, std::span<const Vec3> p_ref,
                                    std::span<const Mat3> R_est, std::span<const Mat3> R_ref, Alignment method,
                                    int align_frames) {
  const std::size_t total = p_est.size();
  if (total == 0) throw DataError("alignment: no matched poses to align");
  if (align_frames == 0 || align_frames < -1) {
    throw ConfigError("alignment", {{"/align_frames", fmt::format("= {}: must be -1 (all) or >= 1", align_frames)}});
  }
  const std::size_t n = align_frames < 0 ? total : std::min<std::size_t>(total, static_cast<std::size_t>(align_frames));
  AlignmentTransform out;
  switch (method) {
    case Alignment::None:
      out.frames_used = 0;
      return out;
    case Alignment::Sim3:
      if (align_frames == 1) {
        throw ConfigError("alignment", {{"/align_frames", "= 1: sim3 alignment uses at least 2 frames"}});
      }
      return umeyama(p_ref.first(n), p_est.first(n), /*known_scale=*/false, /*yaw_only=*/false);
    case Alignment::Se3:
      if (n == 1) {
        out.R_ref_est = R_ref[0] * R_est[0].transpose();
        out.t_ref_est = p_ref[0] - out.R_ref_est * p_est[0];
        out.frames_used = 1;
        return out;
      }
      return umeyama(p_ref.first(n), p_est.first(n), /*known_scale=*/true, /*yaw_only=*/false);
    case Alignment::PosYaw:
      if (n == 1) {
        const Mat3 C_R = R_est[0] * R_ref[0].transpose();
        out.R_ref_est = rot_z(best_yaw(C_R));
        out.t_ref_est = p_ref[0] - out.R_ref_est * p_est[0];
        out.frames_used = 1;
        return out;
      }
      return umeyama(p_ref.first(n), p_est.first(n), /*known_scale=*/true, /*yaw_only=*/true);
  }
  return out;
}

}  // namespace esvo::eval
