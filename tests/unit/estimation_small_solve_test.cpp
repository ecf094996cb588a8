// Estimation: ldlt_inverse3 (the plain C++ twin of the joint step's lane LDLT) agrees with
// Eigen::LDLT<Mat3>(A).solve(Identity) to rounding over every pivot order, and fails exactly when that
// LDLT has a non-positive pivot. Bit-identity is pinned to ldlt_inverse3 itself, not to Eigen.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <cstring>
#include <set>

#include "esvo/common/rng.hpp"
#include "esvo/estimation/small_solve.hpp"

namespace esvo::estimation {
namespace {

bool same_bits(const Mat3& a, const Mat3& b) { return std::memcmp(a.data(), b.data(), sizeof(double) * 9) == 0; }

// A Gram matrix Σ jⱼ jⱼᵀ of random rows with per-axis scales: SPD, every diagonal order occurs.
Mat3 random_spd(Rng& rng) {
  Mat3 A = Mat3::Zero();
  const Vec3 scale(std::pow(10.0, rng.uniform(-3.0, 3.0)), std::pow(10.0, rng.uniform(-3.0, 3.0)),
                   std::pow(10.0, rng.uniform(-3.0, 3.0)));
  const int rows = 3 + static_cast<int>(rng.uniform_index(4));
  for (int k = 0; k < rows; ++k) {
    const Vec3 j(scale.x() * rng.uniform(-1.0, 1.0), scale.y() * rng.uniform(-1.0, 1.0),
                 scale.z() * rng.uniform(-1.0, 1.0));
    A += j * j.transpose();
  }
  return A;
}

TEST(LdltInverse3, MatchesEigenToRoundingOnSpdMatrices) {
  Rng rng(42);
  std::set<int> first_pivots;
  for (int trial = 0; trial < 200000; ++trial) {
    const Mat3 A = random_spd(rng);
    const Eigen::LDLT<Mat3> ldlt(A);
    ASSERT_EQ(ldlt.info(), Eigen::Success);
    ASSERT_GT(ldlt.vectorD().minCoeff(), 0.0);
    const Mat3 expected = ldlt.solve(Mat3::Identity());
    Mat3 got;
    ASSERT_TRUE(ldlt_inverse3(A, &got));
    const double tolerance = 1e-8 * expected.cwiseAbs().maxCoeff();
    ASSERT_LE((got - expected).cwiseAbs().maxCoeff(), tolerance) << "trial " << trial << "\nA =\n"
                                                                 << A << "\ngot\n"
                                                                 << got << "\nexpected\n"
                                                                 << expected;
    first_pivots.insert(static_cast<int>(ldlt.transpositionsP().indices()(0)) * 3 +
                        static_cast<int>(ldlt.transpositionsP().indices()(1)));
  }
  EXPECT_EQ(first_pivots.size(), 6U);  // (0|1|2) then (1|2): all pivot sequences were exercised
}

TEST(LdltInverse3, ReadsOnlyTheLowerTriangle) {
  Rng rng(3);
  for (int trial = 0; trial < 1000; ++trial) {
    const Mat3 A = random_spd(rng);
    Mat3 B = A;
    B(0, 1) = 1e9;
    B(0, 2) = -7.0;
    B(1, 2) = 0.0;
    Mat3 a_inv, b_inv;
    ASSERT_TRUE(ldlt_inverse3(A, &a_inv));
    ASSERT_TRUE(ldlt_inverse3(B, &b_inv));
    EXPECT_TRUE(same_bits(a_inv, b_inv));
  }
}

TEST(LdltInverse3, FailsExactlyWhenAPivotIsNotPositive) {
  Rng rng(9);
  int failures = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Mat3 A = random_spd(rng);
    switch (trial % 4) {
      case 0: {  // rank 2: a zero (or rounding-noise) pivot
        const Vec3 a(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        const Vec3 b(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        A = a * a.transpose() + b * b.transpose();
        break;
      }
      case 1:  // indefinite
        A -= 1.5 * A.diagonal().maxCoeff() *
             Vec3(rng.uniform01(), rng.uniform01(), rng.uniform01()).asDiagonal().toDenseMatrix();
        break;
      case 2:
        A = -A;
        break;
      default:
        A = Mat3::Zero();
        A(1, 1) = rng.uniform(-1.0, 1.0);
        break;
    }
    const Eigen::LDLT<Mat3> ldlt(A);
    const bool eigen_ok = ldlt.info() == Eigen::Success && ldlt.vectorD().minCoeff() > 0.0;
    Mat3 got;
    const bool ok = ldlt_inverse3(A, &got);
    ASSERT_EQ(ok, eigen_ok) << "A =\n" << A;
    if (ok) {
      const Mat3 expected = ldlt.solve(Mat3::Identity());
      EXPECT_LE((got - expected).cwiseAbs().maxCoeff(), 1e-8 * expected.cwiseAbs().maxCoeff()) << "A =\n" << A;
    }
    failures += ok ? 0 : 1;
  }
  EXPECT_GT(failures, 10000);
}

TEST(LdltInverse3, FailsOnNaN) {
  Mat3 A = Mat3::Identity();
  A(2, 1) = std::nan("");
  Mat3 inv;
  EXPECT_FALSE(ldlt_inverse3(A, &inv));
  A = Mat3::Identity();
  A(0, 0) = std::nan("");
  EXPECT_FALSE(ldlt_inverse3(A, &inv));
}

}  // namespace
}  // namespace esvo::estimation
