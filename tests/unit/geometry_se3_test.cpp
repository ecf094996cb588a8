// Geometry: SO(3) / SE(3) properties over curated edge cases (Sophus-style): identity, tiny angles,
// π and near-π, conjugated π rotations, large translations.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "esvo/common/error.hpp"
#include "esvo/geometry/se3.hpp"
#include "support/jacobian_check.hpp"
#include "support/se3_matchers.hpp"

namespace esvo {
namespace {

using test::SE3Near;
constexpr double kPi = std::numbers::pi;

Vec3 unit(double x, double y, double z) { return Vec3(x, y, z).normalized(); }

std::vector<Vec3> curated_rotation_vectors() {
  std::vector<Vec3> w = {
      Vec3::Zero(),
      1e-12 * unit(1, 0, 0),
      1e-9 * unit(0, 1, 0),
      1e-9 * unit(1, -2, 3),
      1e-5 * unit(0, 0, 1),
      1e-5 * unit(-1, 1, 2),
      1e-3 * unit(3, 1, -1),
      0.3 * unit(1, 2, 3),
      1.0 * unit(0, 0, 1),
      2.5 * unit(-1, 0.5, 0.25),
      (kPi - 1e-3) * unit(1, 1, 0),
      (kPi - 1e-6) * unit(0, 1, 1),
      (kPi - 1e-9) * unit(1, 0, 0),
      kPi * unit(1, 0, 0),
      kPi * unit(0, 1, 0),
      kPi * unit(0, 0, 1),
      kPi * unit(1, 1, 1),
  };
  // Conjugated π rotations: S Rπ(a) S⁻¹ = Rπ(S a), built as a product so that rounding is realistic.
  const SO3 S = SO3::exp(Vec3(0.3, -1.1, 0.7));
  for (const Vec3& a : {unit(1, 0, 0), unit(0, 1, 0), unit(1, -1, 2)}) {
    w.push_back((S * SO3::exp(kPi * a) * S.inverse()).log());
  }
  return w;
}

std::vector<Vec3> curated_translations() {
  return {Vec3::Zero(),         Vec3(1e-9, -1e-9, 2e-9), Vec3(0.1, -0.2, 0.3),
          Vec3(-4.0, 2.5, 1.0), Vec3(1e3, -5e2, 2e3),    Vec3(-1e5, 3e4, 1e5)};
}

std::vector<SO3> curated_rotations() {
  std::vector<SO3> r;
  for (const Vec3& w : curated_rotation_vectors()) r.push_back(SO3::exp(w));
  return r;
}

std::vector<SE3> curated_poses() {
  std::vector<SE3> T;
  for (const SO3& R : curated_rotations()) {
    for (const Vec3& t : curated_translations()) T.emplace_back(R, t);
  }
  return T;
}

double matrix_err(const Mat3& a, const Mat3& b) { return (a - b).cwiseAbs().maxCoeff(); }
double scale_of(const SE3& T) { return std::max(1.0, T.translation().norm()); }

// --- SO(3)

TEST(SO3, ExpIsARotation) {
  for (const Vec3& w : curated_rotation_vectors()) {
    const Mat3 R = SO3::exp(w).matrix();
    EXPECT_LT(matrix_err(R * R.transpose(), Mat3::Identity()), 1e-14) << w.transpose();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(SO3, ExpMatchesRodrigues) {
  for (const Vec3& w : curated_rotation_vectors()) {
    const double theta = w.norm();
    const Mat3 expected = theta == 0.0 ? Mat3::Identity() : Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
    EXPECT_LT(matrix_err(SO3::exp(w).matrix(), expected), 1e-14) << w.transpose();
  }
}

TEST(SO3, ExpOfLogIsIdentityMap) {
  for (const SO3& R : curated_rotations()) {
    EXPECT_LT(matrix_err(SO3::exp(R.log()).matrix(), R.matrix()), 1e-14) << R.log().transpose();
  }
}

TEST(SO3, LogOfExpRecoversTheVectorBelowPi) {
  for (const Vec3& w : curated_rotation_vectors()) {
    const Vec3 back = SO3::exp(w).log();
    if (w.norm() < kPi - 1e-7) {
      // Relative to the angle for tiny ones: log must not lose the direction of a 1e-12 rotation.
      EXPECT_LT((back - w).norm(), 1e-15 + 1e-12 * w.norm()) << w.transpose();
      if (w.norm() > 0.0) {
        EXPECT_LT((back - w).norm() / w.norm(), 1e-12) << w.transpose();
      }
    } else {
      // At π, ω and -ω are the same rotation.
      EXPECT_NEAR(back.norm(), w.norm(), 1e-7) << w.transpose();
      EXPECT_LT(std::min((back - w).norm(), (back + w).norm()), 1e-7) << w.transpose();
    }
    EXPECT_LE(back.norm(), kPi + 1e-15);
  }
}

TEST(SO3, Associativity) {
  const auto R = curated_rotations();
  for (std::size_t i = 0; i < R.size(); ++i) {
    const SO3& a = R[i];
    const SO3& b = R[(i * 7 + 3) % R.size()];
    const SO3& c = R[(i * 5 + 1) % R.size()];
    EXPECT_LT(matrix_err(((a * b) * c).matrix(), (a * (b * c)).matrix()), 1e-14);
  }
}

TEST(SO3, InverseAndGroupAction) {
  const Vec3 p(0.4, -1.3, 2.2);
  const auto R = curated_rotations();
  for (std::size_t i = 0; i < R.size(); ++i) {
    const SO3& a = R[i];
    const SO3& b = R[(i * 3 + 2) % R.size()];
    EXPECT_LT(matrix_err((a * a.inverse()).matrix(), Mat3::Identity()), 1e-14);
    EXPECT_LT(matrix_err(a.inverse().matrix(), a.matrix().transpose()), 1e-14);
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-14);
    EXPECT_LT((a * p - a.matrix() * p).norm(), 1e-14);
    EXPECT_LT((a.inverse() * (a * p) - p).norm(), 1e-14);
  }
}

TEST(SO3, HatVee) {
  const Vec3 a(1.0, -2.0, 0.5), b(0.3, 0.7, -1.1);
  EXPECT_LT((hat(a) * b - a.cross(b)).norm(), 1e-15);
  EXPECT_EQ(vee(hat(a)), a);
  EXPECT_EQ(hat(a) + hat(a).transpose(), Mat3::Zero());
}

// exp(ω + δ) ≈ exp(J_l(ω) δ) exp(ω): J_l is d log(exp(ω + δ) exp(ω)⁻¹) / dδ at δ = 0.
TEST(SO3, LeftJacobianMatchesNumeric) {
  for (const Vec3& w : curated_rotation_vectors()) {
    if (w.norm() > kPi - 1e-4) continue;  // ω + δ wraps around at π; covered below by the inverse test
    const SO3 R_inv = SO3::exp(w).inverse();
    const auto f = [&](const Vec3& d) { return (SO3::exp(w + d) * R_inv).log(); };
    EXPECT_TRUE(test::expect_jacobian_near(f, Vec3::Zero().eval(), SO3::left_jacobian(w), 1e-7)) << w.transpose();
  }
}

TEST(SO3, LeftJacobianInverse) {
  for (const Vec3& w : curated_rotation_vectors()) {
    const Mat3 J = SO3::left_jacobian(w);
    const Mat3 J_inv = SO3::left_jacobian_inverse(w);
    // J_l is singular only at 2π; up to π it is well conditioned.
    EXPECT_LT(matrix_err(J * J_inv, Mat3::Identity()), 1e-12) << w.transpose();
    // J_l(ω) ω = ω and J_l(-ω) = J_l(ω)ᵀ.
    EXPECT_LT((J * w - w).norm(), 1e-14);
    EXPECT_LT(matrix_err(SO3::left_jacobian(-w), J.transpose()), 1e-14);
  }
}

TEST(SO3, FromMatrixValidates) {
  const Mat3 R = SO3::exp(Vec3(0.1, 0.2, -0.3)).matrix();
  EXPECT_LT(matrix_err(SO3::from_matrix(R).matrix(), R), 1e-14);
  EXPECT_THROW((void)SO3::from_matrix(2.0 * R), Error);
  EXPECT_THROW((void)SO3::from_matrix(-R), Error);  // reflection, det = -1
  Mat3 nan_R = R;
  nan_R(1, 1) = std::nan("");
  EXPECT_THROW((void)SO3::from_matrix(nan_R), Error);
  EXPECT_THROW((void)SO3(Eigen::Quaterniond(0, 0, 0, 0)), Error);
}

// --- SE(3)

TEST(SE3, ExpOfLogIsIdentityMap) {
  for (const SE3& T : curated_poses()) {
    const SE3 back = SE3::exp(T.log());
    EXPECT_THAT(back, SE3Near(T, 1e-12 * scale_of(T), 1e-14)) << T.log().transpose();
  }
}

TEST(SE3, LogOfExpBelowPi) {
  for (const Vec3& w : curated_rotation_vectors()) {
    if (w.norm() > kPi - 1e-7) continue;
    for (const Vec3& nu : curated_translations()) {
      Vec6 xi;
      xi << nu, w;
      const Vec6 back = SE3::exp(xi).log();
      EXPECT_LT((back - xi).norm(), 1e-11 * std::max(1.0, xi.norm())) << xi.transpose();
    }
  }
}

TEST(SE3, ExpMatchesTheClosedForm) {
  // exp([ν; ω]) = [exp(ω^), V(ω) ν], V = I + (1-cos θ)/θ² ω^ + (θ - sin θ)/θ³ ω^².
  const Vec3 w(0.4, -0.9, 1.3), nu(1.0, 2.0, -0.5);
  const double th = w.norm();
  const Mat3 W = hat(w);
  const Mat3 V = Mat3::Identity() + (1 - std::cos(th)) / (th * th) * W + (th - std::sin(th)) / (th * th * th) * W * W;
  Vec6 xi;
  xi << nu, w;
  const SE3 T = SE3::exp(xi);
  EXPECT_LT((T.translation() - V * nu).norm(), 1e-14);
  EXPECT_LT(matrix_err(T.rotation_matrix(), SO3::exp(w).matrix()), 1e-14);
}

TEST(SE3, AssociativityInverseAndGroupAction) {
  const auto T = curated_poses();
  const Vec3 p(0.5, -0.25, 3.0);
  for (std::size_t i = 0; i < T.size(); ++i) {
    const SE3& a = T[i];
    const SE3& b = T[(i * 7 + 3) % T.size()];
    const SE3& c = T[(i * 11 + 5) % T.size()];
    const double s = scale_of(a) * scale_of(b) * scale_of(c);
    EXPECT_THAT((a * b) * c, SE3Near(a * (b * c), 1e-14 * s, 1e-14));
    EXPECT_THAT(a * a.inverse(), SE3Near(SE3(), 1e-14 * scale_of(a), 1e-14));
    EXPECT_THAT(a.inverse().inverse(), SE3Near(a, 1e-14 * scale_of(a), 1e-14));
    EXPECT_LT(((a * b) * p - a * (b * p)).norm(), 1e-14 * s);
    const Vec4 ph = a.matrix() * Vec4(p.x(), p.y(), p.z(), 1.0);
    EXPECT_LT((ph.head<3>() - a * p).norm(), 1e-14 * scale_of(a));
    EXPECT_LT((a.inverse() * (a * p) - p).norm(), 1e-14 * scale_of(a));
  }
}

// exp(Ad_T ξ) = T exp(ξ) T⁻¹.
TEST(SE3, AdjointProperty) {
  const std::vector<Vec6> xis = {
      (Vec6() << 0, 0, 0, 0, 0, 0).finished(),
      (Vec6() << 1e-9, 0, -1e-9, 1e-9, 0, 0).finished(),
      (Vec6() << 0.1, -0.2, 0.3, 0.01, 0.02, -0.03).finished(),
      (Vec6() << -1.0, 0.5, 2.0, 0.8, -0.4, 0.3).finished(),
  };
  for (const SE3& T : curated_poses()) {
    const Mat6 Ad = T.adjoint();
    for (const Vec6& xi : xis) {
      const SE3 lhs = SE3::exp(Ad * xi);
      const SE3 rhs = T * SE3::exp(xi) * T.inverse();
      const double s = scale_of(T) * scale_of(T) * std::max(1.0, xi.norm());
      EXPECT_THAT(lhs, SE3Near(rhs, 1e-12 * s, 1e-12)) << T.log().transpose() << " | " << xi.transpose();
    }
  }
}

TEST(SE3, FromMatrixRoundTripAndValidation) {
  const SE3 T(SO3::exp(Vec3(0.2, 0.1, -0.4)), Vec3(1, 2, 3));
  EXPECT_THAT(SE3::from_matrix(T.matrix()), SE3Near(T, 1e-14, 1e-14));
  Mat4 bad = T.matrix();
  bad(3, 0) = 0.1;
  EXPECT_THROW((void)SE3::from_matrix(bad), Error);
  bad = T.matrix();
  bad.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_THROW((void)SE3::from_matrix(bad), Error);
}

// T_a_b * T_b_c = T_a_c, with frames placed in a world: the inner indices cancel, points map through.
TEST(SE3, FrameAlgebra) {
  const SE3 T_world_a(SO3::exp(Vec3(0.1, -0.3, 0.2)), Vec3(1.0, 0.0, -2.0));
  const SE3 T_world_b(SO3::exp(Vec3(-2.0, 0.4, 1.0)), Vec3(-3.0, 5.0, 0.5));
  const SE3 T_world_c(SO3::exp(Vec3(0.0, kPi, 0.0)), Vec3(100.0, -40.0, 7.0));
  const SE3 T_a_b = T_world_a.inverse() * T_world_b;
  const SE3 T_b_c = T_world_b.inverse() * T_world_c;
  const SE3 T_a_c = T_world_a.inverse() * T_world_c;
  EXPECT_THAT(T_a_b * T_b_c, SE3Near(T_a_c, 1e-12, 1e-14));
  EXPECT_THAT(T_a_b.inverse(), SE3Near(T_world_b.inverse() * T_world_a, 1e-12, 1e-14));
  const Vec3 p_c(0.3, 0.2, 4.0);
  const Vec3 p_world = T_world_c * p_c;
  EXPECT_LT((T_a_c * p_c - T_world_a.inverse() * p_world).norm(), 1e-12);
  EXPECT_LT((T_a_b * (T_b_c * p_c) - T_a_c * p_c).norm(), 1e-12);
  // The origin of b seen from a is the translation of T_a_b.
  EXPECT_EQ(T_a_b * Vec3::Zero(), T_a_b.translation());
  EXPECT_LT((T_world_a * T_a_b.translation() - T_world_b.translation()).norm(), 1e-12);
}

TEST(SE3, Interpolate) {
  const SE3 a(SO3::exp(Vec3(0.1, 0.2, 0.3)), Vec3(1, 2, 3));
  const SE3 b(SO3::exp(Vec3(-0.5, 1.0, 0.2)), Vec3(-1, 0, 5));
  EXPECT_THAT(interpolate(a, b, 0.0), SE3Near(a, 1e-14, 1e-14));
  EXPECT_THAT(interpolate(a, b, 1.0), SE3Near(b, 1e-14, 1e-14));
  const SO3 dR = a.so3().inverse() * b.so3();
  for (const double s : {0.25, 0.5, 0.9}) {
    const SE3 m = interpolate(a, b, s);
    // Geodesic: the rotation from a covers the fraction s of the angle, about the same axis.
    const SO3 da = a.so3().inverse() * m.so3();
    EXPECT_NEAR(da.angle(), s * dR.angle(), 1e-14);
    EXPECT_LT((da.log() - s * dR.log()).norm(), 1e-14);
    EXPECT_LT((m.translation() - ((1 - s) * a.translation() + s * b.translation())).norm(), 1e-14);
  }
  // Through π: interpolating to a half turn stays on the geodesic.
  const SE3 half_turn(SO3::exp(Vec3(0, 0, kPi)), Vec3::Zero());
  EXPECT_NEAR(interpolate(SE3(), half_turn, 0.5).so3().angle(), kPi / 2, 1e-14);
}

}  // namespace
}  // namespace esvo
